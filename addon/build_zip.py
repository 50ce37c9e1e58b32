"""Builds dist/flowmotion_blender-VERSION.zip: the add-on, the flowmotion package with its compiled
module (under flowmotion_blender/vendor/), the default model (the repository's
models/flowmotion-default.pt, as flowmotion_blender/models/flowmotion-default.pt) and the live
preview's one-pass model (models/flowmotion-one-pass.pt, as flowmotion_blender/models/flowmotion-one-pass.pt).

Usage: python3 addon/build_zip.py [--out dist] [--model file.pt] [--preview-model file.pt]   (after
`make build`; `make addon` runs both). Without a default model the zip is still built, with neither
model (the add-on then asks for a model file); with one, the preview model must be there too.
"""

from __future__ import annotations

import argparse
import ast
import glob
import importlib.util
import os
import sys
import zipfile

REPOSITORY = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ADDON = os.path.join(REPOSITORY, "addon", "flowmotion_blender")
PACKAGE = os.path.join(REPOSITORY, "python", "flowmotion")


def _addon_package():
    """The add-on's package.py (no bpy in it), which names the bundled models and reads checkpoints."""
    spec = importlib.util.spec_from_file_location("flowmotion_blender_package", os.path.join(ADDON, "package.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ADDON_PACKAGE = _addon_package()
DEFAULT_MODEL = os.path.join(REPOSITORY, "models", ADDON_PACKAGE.DEFAULT_MODEL_NAME)
PREVIEW_MODEL = os.path.join(REPOSITORY, "models", ADDON_PACKAGE.PREVIEW_MODEL_NAME)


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


def _check_preview_model(preview_model: str) -> None:
    if not os.path.isfile(preview_model):
        raise SystemExit(f"no preview model at {preview_model}: the live preview's one-pass model is bundled "
                         "with the default model. Distil it from the default model (`flowmotion train "
                         "--guidance-teacher models/flowmotion-default.pt`: it keeps the teacher's length "
                         "estimator), or give one with --preview-model")
    try:
        problems = ADDON_PACKAGE.preview_model_problems(preview_model)
    except ADDON_PACKAGE.ModelUnavailable as error:
        raise SystemExit(f"the preview model is no checkpoint: {error}") from error
    if problems:
        raise SystemExit(f"{preview_model} cannot be the preview model: " + "; ".join(problems))


def build(out: str, model: str = DEFAULT_MODEL, preview_model: str = PREVIEW_MODEL) -> str:
    """-> the zip's path. model: the checkpoint bundled as the default model (skipped, with a note on
    stderr, when the file does not exist); preview_model: the one-pass checkpoint the live preview uses,
    bundled with the default model (SystemExit saying why when it is missing or not one-pass)."""
    native = _files(PACKAGE, ["_native*.so"])
    if not native:
        raise SystemExit(f"no compiled module in {PACKAGE} (flowmotion/_native*.so): build it first "
                         "with `make build`")
    bundled = os.path.isfile(model)
    if bundled:
        _check_preview_model(preview_model)
    path = os.path.join(out, f"flowmotion_blender-{addon_version()}.zip")
    os.makedirs(out, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as archive:
        for source in _files(ADDON, ["*.py"]):
            archive.write(source, f"flowmotion_blender/{os.path.basename(source)}")
        for source in _files(PACKAGE, ["*.py", "*/*.py"]) + native:
            archive.write(source, f"flowmotion_blender/vendor/flowmotion/{os.path.relpath(source, PACKAGE)}")
        if bundled:
            # Stored, not deflated: network weights hardly compress, and deflating them is slow.
            for source, name in ((model, ADDON_PACKAGE.DEFAULT_MODEL_NAME),
                                 (preview_model, ADDON_PACKAGE.PREVIEW_MODEL_NAME)):
                archive.write(source, f"flowmotion_blender/models/{name}", zipfile.ZIP_STORED)
        else:
            print(f"note: no default model at {model}; the zip carries no model (users must choose a model "
                  "file in the add-on preferences)", file=sys.stderr)
    return path


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=os.path.join(REPOSITORY, "dist"), help="output folder")
    parser.add_argument("--model", default=DEFAULT_MODEL, help="checkpoint to bundle as the default model")
    parser.add_argument("--preview-model", default=PREVIEW_MODEL,
                        help="one-pass checkpoint to bundle as the live preview's model")
    args = parser.parse_args(argv)
    print(build(args.out, args.model, args.preview_model))


if __name__ == "__main__":
    main(sys.argv[1:])
