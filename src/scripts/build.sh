#!/usr/bin/env bash
# Install what is missing and build the workspace (incremental after the first time).
source "$(dirname "${BASH_SOURCE[0]}")/common.sh"
install_dependencies
build_workspace "$@"
