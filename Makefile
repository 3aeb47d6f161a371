# The two commands of the README: `make run` and `make test`. Both set up .venv themselves.
.PHONY: setup run test lint bench validate
ARGS ?=

setup:
	@scripts/setup.sh

# `make run`: the kiosk on the default scene. The app picks the camera when one opens, else the
# bundled recording; with no display here the frames go to $(RUN_OUT) instead of a window.
RUN_OUT ?= waterdrop-run.mp4

run: setup
	.venv/bin/python -m app run $(if $(DISPLAY)$(WAYLAND_DISPLAY),,--out $(RUN_OUT) --force) $(ARGS)

test: setup
	.venv/bin/python -m pytest $(ARGS)

lint: setup
	.venv/bin/ruff check .

bench: setup
	.venv/bin/python -m app bench $(ARGS)

validate: setup
	.venv/bin/python -m app validate $(ARGS)
