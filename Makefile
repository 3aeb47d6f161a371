# The two commands of the README: `make run` and `make test`. Both set up .venv themselves.
.PHONY: setup run test lint bench validate
ARGS ?=

setup:
	@scripts/setup.sh

run: setup
	.venv/bin/python -m app run $(ARGS)

test: setup
	.venv/bin/python -m pytest $(ARGS)

lint: setup
	.venv/bin/ruff check .

bench: setup
	.venv/bin/python -m app bench $(ARGS)

validate: setup
	.venv/bin/python -m app validate $(ARGS)
