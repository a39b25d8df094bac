"""From a design file to verified controllers: specs, designs, verification, exports, C code.

``multirate design SPEC.toml --out DIR`` runs all of it; the Python API is
:func:`load_spec` -> :func:`build_designs` -> :func:`verify_designs`, then
:func:`export_designs` (JSON, NPZ, MAT; :func:`read_designs` reads them back) and
:func:`generate_c`. The file format is documented in ``docs/design-files.md``.
"""

from .build import Design, DesignSet, build_designs
from .codegen import CCode, controller_response, generate_c
from .spec import DesignSpec, SpecError, load_spec, parse_spec

__all__ = [
    "CCode",
    "Design",
    "DesignSet",
    "DesignSpec",
    "SpecError",
    "build_designs",
    "controller_response",
    "generate_c",
    "load_spec",
    "parse_spec",
]
