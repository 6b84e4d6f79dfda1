"""MkDocs hooks (``mkdocs.yml``): the generated pages of :mod:`workbench.reports.docs` in the site.

``on_files`` adds ``results.md``, ``benchmarks.md``, ``costs.md`` and every generated
figure as files of the build; ``on_page_markdown`` replaces each ``<!-- study: NAME -->``
line of a page with the table and figure drawn from its stored runs, and puts under each
block of commands what they cost (:mod:`workbench.reports.costs`, from ``make costs``). No page can reach
the site with an unfilled docstring section: ``on_post_page`` refuses a ``{{``.
"""

from __future__ import annotations

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

from workbench.reports.costs import annotate_page, costs_page, costs_root, documented_commands, read_costs
from workbench.reports.docs import (
    api_search_path,
    replace_markers,
    results_pages,
    results_root,
    studies_root,
    study_pages,
)

_TEXTS: dict[str, str] = {}

api_search_path()  # before mkdocstrings looks for workbench.rig (mkdocs.yml: paths)


def on_files(files, config):
    pages = results_pages(results_root())
    texts, figures = study_pages(studies_root())
    _TEXTS.clear()
    _TEXTS.update(texts)
    pages.markdown["costs.md"] = costs_page(read_costs(costs_root()), documented_commands())
    for path, text in pages.markdown.items():
        files.append(File.generated(config, path, content=text))
    for path, content in {**pages.files, **figures}.items():
        files.append(File.generated(config, path, content=content))
    return files


def on_page_markdown(markdown, page, config, files):
    if page.file.src_uri == "costs.md":
        return markdown
    return annotate_page(replace_markers(markdown, _TEXTS), page.file.src_uri, read_costs(costs_root()))


def on_post_page(output, page, config):
    if "{{" in output:
        raise PluginError(f"{page.file.src_uri}: an unfilled '{{{{' reached the page")
    return output
