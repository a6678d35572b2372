"""The ``planner`` command: thin commands that parse, call the library and print.

``main`` (the Typer app and every command but ``compare``), ``compare`` (the
``planner compare`` command) and ``tables`` (the Rich tables the commands print). Exit
status: 0 success, 2 bad input, 3 no feasible plan.

May import: every layer of :mod:`planner`, and :mod:`rl.commands` (the RL commands).
"""
