#!/usr/bin/env bash
echo "make demo: not built yet (see the open issues)" >&2
exit 1
