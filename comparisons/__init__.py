"""Comparison suites from the command line: runs, results tables, reports, figures.

Built on ``gaitbench.problems``, the registered methods and ``gaitbench.logs``. The entry
point is ``gaitbench`` (``cli.main``); each sub-command lives in its own small module.
"""
