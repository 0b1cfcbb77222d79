#!/usr/bin/env bash
# What a newcomer does on a fresh machine: a new venv, no constraints file (pip resolves the newest
# releases pyproject.toml allows), and the README's quick-start commands, read from the README
# itself, run one by one in a copy of this tree. The first must build the gripper with FE: exit 0
# and a complete manifest (.ci/check_manifest.py). The versions it resolved go into the log.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/repo"
git ls-files -z | tar --null -T - -cf - | tar -xf - -C "$tmp/repo"  # the tree as it is, links kept
python3 .ci/quickstart.py README.md > "$tmp/quickstart.txt"
python3 -m venv "$tmp/venv"
export PATH="$tmp/venv/bin:$PATH" VIRTUAL_ENV="$tmp/venv" PYTHONPATH=
unset PIP_CONSTRAINT PIP_REQUIRE_VIRTUALENV
cd "$tmp/repo"
i=0
while IFS= read -r cmd; do
    i=$((i + 1))
    echo "quick start, command $i: $cmd"
    bash -euo pipefail -c "$cmd"
    if [ "$i" = 1 ]; then
        echo "resolved (fresh, no constraints):"
        python -m pip freeze --exclude-editable | grep -i -E '^(numpy|scipy|pydantic|pydantic.core|pyyaml|typer|click|rich|matplotlib|cadquery|cadquery.ocp|manifold3d|trimesh|ngsolve|netgen.mesher|meshio|threadpoolctl|cvxopt|vtk|plotly|python.dateutil)==' | sed 's/^/  /'
        python "$OLDPWD/.ci/check_manifest.py" build/gripper4x2 --fe
    fi
done < "$tmp/quickstart.txt"
[ "$i" = 2 ] || { echo "the README's quick start has $i commands, not 2" >&2; exit 1; }
