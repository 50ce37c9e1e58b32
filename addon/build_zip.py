"""Builds dist/flowmotion_blender-VERSION.zip: the add-on, the flowmotion package with its compiled
module (under flowmotion_blender/vendor/) and the default model (the repository's
models/flowmotion-default.pt, as flowmotion_blender/models/flowmotion-default.pt).

Usage: python3 addon/build_zip.py [--out dist] [--model file.pt]   (after `make build`; `make addon`
runs both). Without a default model the zip is still built (the add-on then asks for a model file).
"""

from __future__ import annotations

import argparse
import ast
import glob
import os
import sys
import zipfile

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON = os.path.join(REPOSITORY, "addon", "flowmotion_blender")
PACKAGE = os.path.join(REPOSITORY, "python", "flowmotion")
DEFAULT_MODEL_NAME = "flowmotion-default.pt"  # the add-on looks for this name (package.py)
DEFAULT_MODEL = os.path.join(REPOSITORY, "models", DEFAULT_MODEL_NAME)


def addon_version() -> str:
    """bl_info["version"] of the add-on's __init__.py, as 'major.minor.patch'."""
    with open(os.path.join(ADDON, "__init__.py"), encoding="utf-8") as handle:
        tree = ast.parse(handle.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "bl_info" for t in node.targets):
            return ".".join(str(v) for v in ast.literal_eval(node.value)["version"])
    raise ValueError(f"{ADDON}/__init__.py has no bl_info")


def _files(folder: str, patterns) -> list:
    return sorted(p for pattern in patterns for p in glob.glob(os.path.join(folder, pattern)) if os.path.isfile(p))


def build(out: str, model: str = DEFAULT_MODEL) -> str:
    """-> the zip's path. model: the checkpoint bundled as the default model (skipped, with a note on
    stderr, when the file does not exist)."""
    native = _files(PACKAGE, ["_native*.so"])
    if not native:
        raise SystemExit(f"no compiled module in {PACKAGE} (flowmotion/_native*.so): build it first "
                         "with `make build`")
    path = os.path.join(out, f"flowmotion_blender-{addon_version()}.zip")
    os.makedirs(out, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for source in _files(ADDON, ["*.py"]):
            archive.write(source, f"flowmotion_blender/{os.path.basename(source)}")
        for source in _files(PACKAGE, ["*.py", "*/*.py"]) + native:
            archive.write(source, f"flowmotion_blender/vendor/flowmotion/{os.path.relpath(source, PACKAGE)}")
        if os.path.isfile(model):
            # Stored, not deflated: network weights hardly compress, and deflating them is slow.
            archive.write(model, f"flowmotion_blender/models/{DEFAULT_MODEL_NAME}", zipfile.ZIP_STORED)
        else:
            print(f"note: no default model at {model}; the zip carries none (users must choose a model "
                  "file in the add-on preferences)", file=sys.stderr)
    return path


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(REPOSITORY, "dist"), help="output folder")
    parser.add_argument("--model", default=DEFAULT_MODEL, help="checkpoint to bundle as the default model")
    args = parser.parse_args(argv)
    print(build(args.out, args.model))


if __name__ == "__main__":
    main(sys.argv[1:])
