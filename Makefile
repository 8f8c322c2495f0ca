# The two commands of the README:
#   make lab    open the course (JupyterLab on notebooks/)
#   make test   run every test: the library tests, every notebook under nbval, and the
#               lessons in a real JupyterLab in headless chromium (test-browser)
# Both create the virtual environment .venv when it is missing.

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV ?= .venv
BIN := $(VENV)/bin
# The CPU build of torch; install it before the package so pip does not resolve a CUDA build.
TORCH_SPEC ?= torch==2.13.0
STAMP := $(VENV)/.installed
# Headless rendering for tests: off-screen EGL, static images in notebooks.
HEADLESS := VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow PYVISTA_OFF_SCREEN=true \
	PYVISTA_JUPYTER_BACKEND=static MPLBACKEND=Agg PYTHONWARNINGS=ignore
PYTEST_WORKERS ?= 2

.PHONY: lab test test-lib test-notebooks test-browser env blender-env clean-env

env: $(STAMP)

$(STAMP): pyproject.toml tools/package.json
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet "$(TORCH_SPEC)"
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	npm install --prefix tools --no-audit --no-fund --loglevel=error
	@touch $(STAMP)

# JupyterLab refuses to run as root unless told; root is common in containers.
LAB_FLAGS ?= $(if $(filter 0,$(shell id -u)),--allow-root)

lab: $(STAMP)
	$(BIN)/jupyter lab $(LAB_FLAGS) notebooks/

test: test-lib test-notebooks test-browser

# Blender (PyPI bpy, Python 3.11 only, ~1 GB) lives in its own environment, .venv-blender.
# Where it cannot be made (no python3.11), the Blender tests skip and say why.
blender-env:
	-bash tools/make_blender_env.sh

test-lib: $(STAMP) blender-env
	$(HEADLESS) $(BIN)/python -m pytest -n $(PYTEST_WORKERS) --ignore=tests/browser tests

test-notebooks: $(STAMP)
	$(HEADLESS) $(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadfile --nbval -p no:cacheprovider notebooks

# Installs Debian's chromium when it is missing (root or sudo), then drives JupyterLab.
test-browser: $(STAMP)
	bash tests/browser/ensure_chromium.sh
	AUTOCONNECT_LITE_BROWSER=1 $(BIN)/python -m pytest -p no:xdist -p no:cacheprovider -q tests/browser

clean-env:
	rm -rf $(VENV) .venv-blender
