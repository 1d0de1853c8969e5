"""Layer 6, reports: formatting what the layers below computed (text, Markdown, HTML,
JSON, CSV, plots) and exporting the chain (PRISM, GraphML, dot). Reports only format.
"""
