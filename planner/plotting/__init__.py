"""Pictures of plans: route maps with flown paths (``routes``), the stop timeline as a
Gantt chart (``timeline``) and delivery-time histograms (``histogram``); ``canvas`` holds
what they share (axes, truck colours, PNG output).

May import: :mod:`planner.model`, :mod:`planner.io`, :mod:`planner.evaluation`.
"""
