"""Reading and writing files: instance and solution JSON, TSPLIB import, atomic writes.

``json_io`` loads, parses and writes the JSON forms of :mod:`planner.model` objects;
``readers`` builds those objects from decoded JSON (defaults filled in, every field checked
by the typed access of ``fields``); ``tsplib`` imports TSPLIB / VRPLIB instances; ``files``
reads JSON and writes any file atomically; ``schema`` ships the JSON Schemas of both files.

May import: :mod:`planner.model`.
"""
