"""Reading and writing files: instance and solution JSON, TSPLIB import, atomic writes.

``json_io`` maps the JSON forms to :mod:`planner.model` objects (defaults filled in,
every field checked by the typed readers of ``fields``); ``tsplib`` imports TSPLIB /
VRPLIB instances; ``files`` reads JSON and writes any file atomically.

May import: :mod:`planner.model`.
"""
