"""dualquat: dual quaternions and a SIMD batch engine, on numpy arrays without copies.

Rigid motions are unit dual quaternions given as arrays of 8 floats, ``(8,)`` for one and
``(n, 8)`` for a batch, in the order named by the ``order=`` keyword that every function taking
or returning one has:

- ``order="wxyz"`` (the default): ``[rw, rx, ry, rz, dw, dx, dy, dz]``, the order of
  pytransform3d, dqrobotics and the source document;
- ``order="xyzw"``: ``[rx, ry, rz, rw, dx, dy, dz, dw]``, glam's (and scipy's scalar-last).

A motion "rotate by r, then translate by t" is ``r + eps * (t r) / 2``; ``transform_points``
computes ``p' = R p + t``. Robot arms: ``Chain`` (URDF or screws; FK, Jacobians, IK, one
configuration or a batch). See ``help(dualquat.transform_points)`` and the stub file
``_native.pyi`` for each function's contract.
"""

from ._native import (
    Chain,
    IkResult,
    Skin,
    backend,
    from_matrix,
    from_rotation_translation,
    from_screw,
    inverse,
    multiply,
    normalize,
    num_threads,
    sclerp,
    to_matrix,
    to_rotation_translation,
    to_screw,
    transform_file,
    transform_points,
    transform_vectors,
    transform_xyz,
)

__all__ = [
    "Chain",
    "IkResult",
    "Skin",
    "backend",
    "from_matrix",
    "from_rotation_translation",
    "from_screw",
    "inverse",
    "multiply",
    "normalize",
    "num_threads",
    "sclerp",
    "to_matrix",
    "to_rotation_translation",
    "to_screw",
    "transform_file",
    "transform_points",
    "transform_vectors",
    "transform_xyz",
]
