"""C code generation for controllers (docs/guides/codegen.md).

``generate(controller, out_dir, name, precision="double")`` writes a C99 module of a
controller block, a composition of blocks, a python-control LTI system or a ``design.*``
result, whose arithmetic is the simulated block's operation for operation.
"""

from .composition import Composition
from .files import MANIFEST
from .generate import generate
from .lti import lti_block

__all__ = ["MANIFEST", "Composition", "generate", "lti_block"]
