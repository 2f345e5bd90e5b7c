#!/bin/sh
# Renders the module diagram (docs/modules.dot) to docs/images/modules.svg.
# Needs Graphviz (Debian: apt-get install graphviz). Run from anywhere.
set -e
cd "$(dirname "$0")"
dot -Tsvg modules.dot -o images/modules.svg
