# Two commands for a fresh machine:  make demo  (set up, rig/animate the bundled sample)  and  make test.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
NODE_DIR := .cache/node
VALIDATOR := $(NODE_DIR)/node_modules/gltf-validator/package.json
APP_ASSETS := animatable/app/static/vendor/three/build/three.module.js

.PHONY: setup demo test serve clean

setup: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml requirements.lock
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet -c requirements.lock -e '.[dev,train]'
	touch $@

$(VALIDATOR):
	npm install --silent --no-audit --no-fund --prefix $(NODE_DIR) gltf-validator@2.0.0-dev.3.10

# The web app's three.js (and, for its browser test, playwright-core) from npm, copied into the package: offline after.
$(APP_ASSETS):
	npm install --silent --no-audit --no-fund --prefix $(NODE_DIR) three@0.187.0 playwright-core@1.65.2
	$(BIN)/python -m animatable.app.assets $(NODE_DIR)/node_modules/three

serve: setup $(APP_ASSETS)
	$(BIN)/animatable serve

demo: setup
	$(BIN)/animatable demo -o out/demo.glb

test: setup $(VALIDATOR) $(APP_ASSETS)
	ANIMATABLE_REQUIRE_VALIDATOR=1 NODE_PATH=$(abspath $(NODE_DIR))/node_modules $(BIN)/python -m pytest -q -n 2 --dist loadgroup

clean:
	rm -rf $(VENV) $(NODE_DIR) out
