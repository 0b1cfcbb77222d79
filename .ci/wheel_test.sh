#!/usr/bin/env bash
# The wheel a user installs: build it, check it carries the package data as real files, install it
# (not editable) into a fresh venv with the constraints file, and run the tool from an empty folder
# with nothing of this repository on the path.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$PWD
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 -m pip wheel --no-deps -q -w "$tmp/dist" .
wheel=$(ls "$tmp"/dist/sponge_fab-*.whl)
python3 - "$wheel" <<'PY'
import stat, sys, zipfile
names = {i.filename: i for i in zipfile.ZipFile(sys.argv[1]).infolist()}
need = ["sponge_fab/py.typed", "sponge_fab/data/published.yaml", "sponge_fab/data/materials.yaml",
        "sponge_fab/data/fe_fidelity.yaml", "sponge_fab/molds/fdm-0.4.yaml", "sponge_fab/molds/resin.yaml",
        "sponge_fab/templates/gripper4x2.yaml", "sponge_fab/templates/paper_L36.yaml"]
missing = [n for n in need if n not in names]
links = [n for n, i in names.items() if stat.S_ISLNK(i.external_attr >> 16)]
assert not missing, f"wheel lacks {missing}"
assert not links, f"wheel holds symbolic links {links}"
assert all(names[n].file_size > 0 for n in need if not n.endswith("py.typed"))
print(f"wheel: {len(names)} files, package data present as real files")
PY
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/python" -m pip install -q -c "$repo/constraints.txt" "$wheel"
mkdir "$tmp/empty"
cd "$tmp/empty"
export PATH="$tmp/venv/bin:$PATH" PYTHONPATH=
sponge-fab --version
sponge-fab templates
sponge-fab new gripper4x2 -o gripper.yaml
sponge-fab predict gripper.yaml > /dev/null
sponge-fab build gripper.yaml --no-fe -o out
python - <<'PY'
import json, pathlib, sponge_fab
assert "site-packages" in sponge_fab.__file__, sponge_fab.__file__  # the installed wheel, not the repo
m = json.loads(pathlib.Path("out/manifest.json").read_text())
listed = {f["path"] for f in m["files"]}
on_disk = {p.relative_to("out").as_posix() for p in pathlib.Path("out").rglob("*") if p.is_file()}
assert on_disk - {"manifest.json"} == listed, on_disk ^ listed
assert {"report.html", "casting.md", "gripper4x2_tray_core.3mf"} <= listed
print(f"wheel install: build --no-fe wrote {len(listed)} files from an empty folder")
PY
