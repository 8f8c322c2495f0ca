# The two commands of the README:
#   make lab    open the course (JupyterLab on notebooks/)
#   make test   run every test: lint, the library tests, every notebook under nbval, the
#               rendered course (book), and the lessons in a real JupyterLab and the course's
#               site in headless chromium (test-browser)
#   make book   the rendered course: every lesson and appendix executed, then a static site
#               in _build/html/ (open _build/html/index.html)
# Both create the virtual environment .venv when it is missing, from the lock
# requirements.txt: every package at the exact version the course was tested with.
#
# Upgrades, on purpose:
#   make lock          regenerate the locks from pyproject.toml's ranges (pip-compile)
#   make test-latest   build .venv-latest from the ranges (the newest releases) and run the
#                      whole suite there, so a new JupyterLab, pyvista, VTK or torch is tried
#                      before the lock moves (not run by CI)

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV ?= .venv
BIN := $(VENV)/bin
LOCK := requirements.txt
BLENDER_LOCK := requirements/blender.txt
# Where pip finds the CPU build of torch the lock names (torch==2.13.0+cpu) when no local wheel
# folder has it: set it to PyTorch's CPU wheel index, e.g. make env TORCH_INDEX=<that index>.
TORCH_INDEX ?=
PIP_INDEX := $(if $(TORCH_INDEX),--extra-index-url $(TORCH_INDEX))
# lock: the exact versions of $(LOCK); ranges: the newest releases pyproject.toml allows.
INSTALL ?= lock
STAMP := $(VENV)/.installed-$(INSTALL)
# Headless rendering for tests: off-screen EGL, static images in notebooks.
HEADLESS := VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow PYVISTA_OFF_SCREEN=true \
	PYVISTA_JUPYTER_BACKEND=static MPLBACKEND=Agg PYTHONWARNINGS=ignore
PYTEST_WORKERS ?= 2
PIP_COMPILE := $(BIN)/pip-compile --quiet --strip-extras --allow-unsafe --no-emit-index-url \
	--no-emit-find-links

.PHONY: lab test lint test-lib test-notebooks test-browser book env blender-env clean-env lock test-latest

env: $(STAMP)

$(STAMP): $(LOCK) pyproject.toml tools/package-lock.json
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	@rm -f $(VENV)/.installed-*
ifeq ($(INSTALL),lock)
	$(BIN)/python -m pip install --quiet $(PIP_INDEX) -r $(LOCK)
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
else
	$(BIN)/python -m pip install --quiet --upgrade $(PIP_INDEX) pip setuptools
	$(BIN)/python -m pip install --quiet --upgrade $(PIP_INDEX) -e ".[dev]"
	$(BIN)/python -m pip list --format=freeze > $(VENV)/resolved.txt
	@echo "$(VENV): installed from the ranges; what moved against the lock:"
	@$(BIN)/python tools/lock_diff.py $(LOCK) $(VENV)/resolved.txt
endif
	npm ci --prefix tools --no-audit --no-fund --loglevel=error
	@touch $(STAMP)

# JupyterLab refuses to run as root unless told; root is common in containers.
LAB_FLAGS ?= $(if $(filter 0,$(shell id -u)),--allow-root)

lab: $(STAMP)
	$(BIN)/jupyter lab $(LAB_FLAGS) notebooks/

test: lint test-lib test-notebooks book test-browser

lint: $(STAMP)
	$(BIN)/ruff check autoconnect_lite tests
	$(BIN)/ruff format --check autoconnect_lite tests

# Blender (PyPI bpy, Python 3.11 only, ~1 GB) lives in its own environment, .venv-blender.
# Where it cannot be made (no python3.11), the Blender tests skip and say why.
blender-env:
	-bash tools/make_blender_env.sh

test-lib: $(STAMP) blender-env
	$(HEADLESS) $(BIN)/python -m pytest -n $(PYTEST_WORKERS) --ignore=tests/browser tests

test-notebooks: $(STAMP)
	$(HEADLESS) $(BIN)/python -m pytest -n $(PYTEST_WORKERS) --dist loadfile --nbval -p no:cacheprovider notebooks

# Each notebook executed once (nbclient, in notebooks/, headless: static 3D pictures) into
# _build/executed/, then Sphinx + myst-nb render those into _build/html/ without executing.
book: $(STAMP)
	$(HEADLESS) $(BIN)/python tools/build_book.py --jobs $(PYTEST_WORKERS)

# Installs Debian's chromium when it is missing (root or sudo), then drives JupyterLab.
test-browser: $(STAMP)
	bash tests/browser/ensure_chromium.sh
	AUTOCONNECT_LITE_BROWSER=1 $(BIN)/python -m pytest -p no:xdist -p no:cacheprovider -q tests/browser

clean-env:
	rm -rf $(VENV) .venv-blender .venv-latest

# Regenerate the locks from the ranges: pyproject.toml (+ the CPU torch of
# requirements/torch-cpu.in), Blender's bpy, the Node tools; environment.yml follows the lock.
lock: $(STAMP)
	$(PIP_COMPILE) --upgrade --extra dev --output-file $(LOCK) pyproject.toml requirements/torch-cpu.in
	$(PIP_COMPILE) --upgrade --output-file $(BLENDER_LOCK) requirements/blender.in
	$(BIN)/python tools/write_environment_yml.py $(LOCK) environment.yml
	cd tools && npm install --package-lock-only --no-audit --no-fund --loglevel=error

# The whole suite on the newest releases the ranges allow, in its own environment.
test-latest:
	$(MAKE) test VENV=.venv-latest INSTALL=ranges
