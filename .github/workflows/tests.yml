# The reduced tier (every test that does not run MuJoCo) on every push and pull request, over
# the Python versions pyproject.toml supports, and the wheel installed outside the checkout;
# the full-body tier (the tests that run MuJoCo) nightly and on demand.
name: tests

on:
  push:
  pull_request:
  schedule:
    - cron: "23 3 * * *"
  workflow_dispatch:

concurrency:
  group: ${{ github.workflow }}-${{ github.event_name }}-${{ github.ref }}
  cancel-in-progress: true

permissions:
  contents: read

jobs:
  reduced:
    name: reduced tier, Python ${{ matrix.python-version }}
    runs-on: ubuntu-latest
    timeout-minutes: 30
    strategy:
      fail-fast: false
      matrix:
        python-version: ["3.10", "3.11", "3.12"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python-version }}
          cache: pip
          cache-dependency-path: pyproject.toml
      # Not editable: the tests import the installed package, as a user would.
      - name: Install
        run: python -m pip install ".[test,report,cluster]"
      - name: Tests
        run: pytest -q -m "not fullbody"

  wheel:
    name: wheel installed outside the checkout
    runs-on: ubuntu-latest
    timeout-minutes: 20
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
          cache: pip
          cache-dependency-path: pyproject.toml
      - name: Build the wheel
        run: python -m pip wheel --no-deps -w "$RUNNER_TEMP/wheel" .
      - name: Install it in a fresh venv
        run: |
          python -m venv "$RUNNER_TEMP/venv"
          "$RUNNER_TEMP/venv/bin/pip" install "$RUNNER_TEMP"/wheel/*.whl
      - name: Run it from outside the checkout
        working-directory: ${{ runner.temp }}
        run: |
          "$RUNNER_TEMP/venv/bin/crowdwalk" --version
          "$RUNNER_TEMP/venv/bin/python" -m crowdwalk episode --Z 0 --duration 1 --json
          "$RUNNER_TEMP/venv/bin/python" -c "import crowdwalk, crowdwalk.wbc.tasks, crowdwalk.sims.body.physics; assert crowdwalk.__file__.startswith('$RUNNER_TEMP/venv/'), crowdwalk.__file__"

  fullbody:
    name: full-body tier
    if: github.event_name == 'schedule' || github.event_name == 'workflow_dispatch'
    runs-on: ubuntu-latest
    timeout-minutes: 120
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip
          cache-dependency-path: pyproject.toml
      - name: Install
        run: python -m pip install ".[test,report,cluster]"
      - name: Tests
        run: pytest -q -m fullbody
