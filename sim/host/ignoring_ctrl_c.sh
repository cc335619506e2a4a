#!/bin/sh
# Starts the Python interpreter named by QBO_HELPER_PYTHON with the arguments given, SIGINT
# ignored: an ignored signal stays ignored through exec, so the interpreter is born
# ignoring Ctrl-C (sim/host/lifetime.py's children_ignore_ctrl_c).
trap '' INT
exec "$QBO_HELPER_PYTHON" "$@"
