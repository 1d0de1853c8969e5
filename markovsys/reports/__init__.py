"""Layer 6, reports: formatting what the layers below computed (text, Markdown, HTML,
JSON, CSV, plots) and exporting the chain (PRISM, GraphML, dot). Reports only format.

:mod:`~markovsys.reports.run_report`
    The report of a run (``results.json``, ``states.csv``, ``report.md``, ``report.html``).
:mod:`~markovsys.reports.study_report`
    The report of a design study (tables, plots, ``report.md``, ``report.html``).
:mod:`~markovsys.reports.formatting`
    What both write the same way: numbers, tables, the page, the plots' canvas, files.
:mod:`~markovsys.reports.export`
    The chain for other tools.
"""
