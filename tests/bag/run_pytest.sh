#!/bin/sh
# run_pytest.sh VENV_PYTHON PYTEST_ARGS...: pytest with bag2dataset's venv
# python (it has rosbags), or with Debian's python3 where the venv is absent
# (the tests then skip, saying which command makes it).
py="$1"
shift
[ -x "$py" ] || py=/usr/bin/python3
exec "$py" -m pytest "$@"
