"""Sphinx configuration of the rendered course (``make book``).

``tools/build_book.py`` executes every lesson and appendix into ``_build/executed/`` and
builds this site from there (``sphinx-build -c book _build/executed _build/html``): myst-nb
renders the stored outputs and executes nothing. Everything the pages need ships with the
installed packages (the theme, its fonts and scripts) and the Node tools (MathJax), so the
site builds and reads offline.
"""

from pathlib import Path

project = "autoconnect-lite"
author = "the autoconnect-lite course"
copyright = "the autoconnect-lite authors"

extensions = ["myst_nb"]
exclude_patterns = ["**.ipynb_checkpoints", "_sources"]

# the notebooks were executed by tools/build_book.py; render what they hold
nb_execution_mode = "off"
nb_merge_streams = True
# a cell's markdown output (the course's tables) is parsed as MyST: tables and math
nb_render_markdown_format = "myst"
# an ipywidgets control needs a kernel: show the picture it carries (image/png, e.g. a pose
# player's frame strip) or its text note, never the widget view, whose script would have to
# come from a CDN
nb_mime_priority_overrides = [
    ("html", "application/vnd.jupyter.widget-view+json", None),
    ("html", "application/javascript", None),
]
nb_ipywidgets_js = {}
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "html_image"]
# $...$ and $$...$$ are typeset by MathJax from the site itself: its one-file SVG build, from
# the Node tools (tools/package.json, installed by make env). Without it, the page asks a
# CDN for MathJax, and offline the TeX stays as written.
MATHJAX = Path(__file__).resolve().parents[1] / "tools/node_modules/mathjax/es5/tex-svg.js"
if MATHJAX.is_file():
    html_static_path = [str(MATHJAX)]
    mathjax_path = MATHJAX.name

html_theme = "sphinx_book_theme"
html_title = "autoconnect-lite: Auto-Connect on a CPU"
html_theme_options = {
    "show_toc_level": 2,
    "use_download_button": True,
    "use_fullscreen_button": False,
    "home_page_in_toc": True,
}
html_show_sourcelink = False
html_copy_source = False
