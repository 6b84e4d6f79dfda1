"""Report builder: rebuilds every figure and table from stored results into an HTML page.

``workbench-report [--results DIR] [--out DIR]`` reads run directories (each with
a ``run.json`` and its tidy tables) and the benchmark tables, and writes
``index.html`` with figures, tables (CSV, Markdown, LaTeX) and, beside each of
the paper's claims, what was measured. It never runs an experiment.
"""

# The folder reports/ is installed as workbench.reports (pyproject.toml's package-dir); importing it under
# the generic top-level name 'reports', as a checkout's working directory would allow, is refused.
if __name__ != "workbench.reports":
    raise ImportError(f"{__name__!r} is not a package of its own; import workbench.reports")
