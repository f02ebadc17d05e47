"""Type stubs of ``dualquat._native`` (the functions ``dualquat`` re-exports).

Conventions shared by every function:

- A dual quaternion is an ``(8,)`` array, a batch an ``(n, 8)`` array, in ``order``:
  ``"wxyz"`` (default; pytransform3d, dqrobotics) ``[rw, rx, ry, rz, dw, dx, dy, dz]`` or
  ``"xyzw"`` (glam, scipy scalar-last) ``[rx, ry, rz, rw, dx, dy, dz, dw]``. Any array-like of
  real numbers is accepted there and read once as float64.
- Batch arguments broadcast over one leading dimension: lengths equal, or 1, or unbatched.
- Errors: ``TypeError`` for a wrong type or dtype, ``ValueError`` for a wrong shape, a
  refused input (the crate's message), or arrays that share memory where they must not;
  files: ``FileNotFoundError`` / ``PermissionError`` / ``OSError`` / ``ValueError``.
"""

from os import PathLike
from typing import Literal, Optional, TypedDict, TypeVar, Union

import numpy as np
import numpy.typing as npt

Order = Literal["wxyz", "xyzw"]
ArrayLike = npt.ArrayLike
F64 = npt.NDArray[np.float64]
F32 = npt.NDArray[np.float32]
_P = TypeVar("_P", npt.NDArray[np.float32], npt.NDArray[np.float64])

def num_threads() -> int:
    """Threads of rayon's pool, which large engine calls split across (``RAYON_NUM_THREADS``
    when set before the first call, else one per core)."""

def backend() -> str:
    """The f32 engine's SIMD backend on this CPU: ``"avx512"``, ``"avx2"``, ``"portable"`` or
    ``"reference"`` (``DUALQUAT_BACKEND`` chooses one when set to an available name)."""

def transform_points(
    dq: ArrayLike, points: _P, *, out: Optional[_P] = None, order: Order = "wxyz"
) -> _P:
    """``p' = R p + t`` for each row of an ``(n, 3)`` float32 or float64 array.

    ``dq`` is one motion ``(8,)`` or one per point ``(n, 8)``. The result has the dtype of
    ``points`` (float32 points take a float64 ``dq`` too: it is rounded to float32 and the f32
    SIMD engine runs; float64 points run the engine's f64 kernel).

    - ``out=None``: a new array (F order when ``points`` is column-major, else C order).
    - ``out=points`` (or another view of exactly the same elements): in place, and ``out``
      is returned.
    - ``out=<array>``: written and returned; same dtype and shape as ``points``; an ``out``
      that shares memory with ``points`` (other than being it) is a ``ValueError``.

    Memory: C-order rows, rows of a wider array (``a[:, :3]`` of an ``(n, k)`` array), and
    column-major arrays (F order, ``a.T`` of a ``(3, n)`` array) are used where they are, no
    copy. Any other layout (unaligned data, strides that are not whole elements, negative or
    zero strides) is copied once into a C-order array by numpy, moved, and copied back when
    it is the output: never misread. A dtype other than float32/float64 (ints, float16,
    big-endian) is a ``TypeError``: convert it yourself (``np.asarray(p, np.float64)``).

    The GIL is released while the engine runs; large arrays are split across
    ``num_threads()`` threads. Empty arrays give empty results. NaN propagates to its row.
    """

def transform_vectors(
    dq: ArrayLike, vectors: _P, *, out: Optional[_P] = None, order: Order = "wxyz"
) -> _P:
    """``v' = R v`` (rotation only: directions, normals), otherwise as ``transform_points``."""

def transform_xyz(
    dq: ArrayLike, x: _P, y: _P, z: _P, *, order: Order = "wxyz"
) -> None:
    """``(x, y, z) = R (x, y, z) + t`` in place on three 1-D float32 or float64 columns of
    one length and dtype (separate arrays, or fields of a structured array such as PDAL's).
    Contiguous aligned columns are used where they are; strided or unaligned ones (packed
    structured fields) are copied once, moved and copied back. ``dq`` as in
    ``transform_points``."""

def multiply(a: ArrayLike, b: ArrayLike, *, order: Order = "wxyz") -> F64:
    """The product ``a * b`` per element: the motion ``b`` followed by ``a``."""

def inverse(a: ArrayLike, *, order: Order = "wxyz") -> F64:
    """The general inverse (for a unit dual quaternion, its conjugate)."""

def normalize(a: ArrayLike, *, order: Order = "wxyz") -> F64:
    """Divides by the dual-number norm: unit real part, real part orthogonal to the dual."""

def sclerp(a: ArrayLike, b: ArrayLike, t: ArrayLike, *, order: Order = "wxyz") -> F64:
    """Screw linear interpolation ``a (a^-1 b)^t`` along the shortest path (``b`` negated when
    the real parts' dot is negative); ``a`` and ``b`` are normalised first; ``t`` a number or
    an ``(n,)`` array. Zero or non-finite inputs give NaN."""

def from_matrix(m: ArrayLike, *, order: Order = "wxyz") -> F64:
    """``(4, 4)`` or ``(n, 4, 4)`` homogeneous matrices (``p' = M @ [p, 1]``) to dual
    quaternions. A matrix that is not a rigid motion (a reflection, a scale, a shear, a last
    row other than ``0 0 0 1``, NaN) is a ``ValueError`` naming it; the nearest rotation is
    taken for ones within the tolerance, which follows the array's precision: float64 (and
    lists, ints) within 1e-9 (the crate's ``DDualQuat::RIGID_EPSILON``), a float32 array
    within 1e-4 (``DualQuat::RIGID_EPSILON``: a rotation computed and stored in float32
    carries errors of 1e-7 to 1e-5, never orthonormal to 1e-9). The result is float64."""

def to_matrix(dq: ArrayLike, *, order: Order = "wxyz") -> F64:
    """Dual quaternions to ``(4, 4)`` / ``(n, 4, 4)`` homogeneous matrices."""

def from_rotation_translation(
    q: ArrayLike, t: ArrayLike, *, order: Order = "wxyz"
) -> F64:
    """"Rotate by ``q``, then translate by ``t``": ``q`` a ``(4,)``/``(n, 4)`` quaternion in
    ``order`` (``"wxyz"``: w first), normalised here (zero or non-finite is a ``ValueError``);
    ``t`` a ``(3,)``/``(n, 3)`` translation."""

def to_rotation_translation(
    dq: ArrayLike, *, order: Order = "wxyz"
) -> tuple[F64, F64]:
    """``(q, t)``: each motion's rotation quaternion (in ``order``, as stored: no sign
    canonicalisation) and translation."""

def from_screw(
    direction: ArrayLike,
    point: ArrayLike,
    angle: ArrayLike,
    displacement: ArrayLike,
    *,
    order: Order = "wxyz",
) -> F64:
    """The screw displacement of the source document: a rotation by ``angle`` (radians) about
    the line through ``point`` along ``direction`` (normalised here) and a translation by
    ``displacement`` along it. ``direction``/``point`` ``(3,)`` or ``(n, 3)``, ``angle`` and
    ``displacement`` numbers or ``(n,)``; they broadcast. A zero direction is a
    ``ValueError``."""

def to_screw(
    dq: ArrayLike, *, order: Order = "wxyz"
) -> tuple[F64, F64, F64, F64]:
    """``(direction, moment, angle, displacement)`` of each motion's screw (Plücker line of
    unit direction and moment ``point x direction``), angle in ``[0, pi]``. The identity is
    angle 0 about +X; a pure translation ``t`` is angle 0, displacement ``|t|`` along
    ``t/|t|``. Zero or non-finite input gives NaN."""

class Summary(TypedDict):
    input_format: str
    output_format: str
    points: int
    normals: bool
    chunks: int
    seconds: float
    transform_seconds: float

def transform_file(
    src: Union[str, PathLike[str]],
    dst: Union[str, PathLike[str]],
    dq: ArrayLike,
    *,
    order: Order = "wxyz",
    kernel: Literal["f64", "f32"] = "f64",
    chunk_points: int = 1048576,
) -> Summary:
    """Transforms every point of a LAS/LAZ, PLY or PCD file into ``dst`` by one ``(8,)``
    motion, streaming in chunks of ``chunk_points``. ``dst``'s format comes from its
    extension (``.las`` <-> ``.laz`` converts; PLY and PCD keep their format and encoding).
    Every attribute other than the position (and the normal, rotated) is kept byte for byte;
    LAS integers are the correctly rounded values of the f64 motion (``kernel="f64"``).
    The output is written to a temporary file and renamed when complete: on any error nothing
    is left and an existing ``dst`` is untouched; ``src == dst`` is refused. The GIL is
    released for the whole call, and the arguments pickle (paths and an array), so it runs as
    a task on Dask / multiprocessing workers as it is."""

class Skin:
    """A mesh in its bind pose for linear-blend (LBS) and dual-quaternion (DQS) skinning.

    ``positions`` ``(n, 3)``; ``joints`` ``(n, k)`` integer joint indices (``k`` = 1 to 4
    influences per vertex, 0..65535); ``weights`` ``(n, k)`` floats used as stored (finite, not
    negative, not all zero per vertex; integer dtypes are refused: divide normalized uint8 /
    uint16 weights first); ``normals`` ``(n, 3)`` optional. Validated once here (``ValueError``
    naming the vertex); each call takes a palette.
    """

    def __init__(
        self,
        positions: ArrayLike,
        joints: ArrayLike,
        weights: ArrayLike,
        *,
        normals: Optional[ArrayLike] = None,
    ) -> None: ...
    def __len__(self) -> int: ...
    def lbs(
        self, palette: ArrayLike, *, order: Order = "wxyz"
    ) -> tuple[F32, Optional[F32]]:
        """``p' = sum w_i M_i p``: ``palette`` ``(n_joints, 4, 4)`` matrices (any affine) or
        ``(n_joints, 8)`` dual quaternions. Returns float32 ``(positions, normals or None)``;
        normals by the blended matrix (rigid palettes) or its cofactor, not renormalised."""
    def dqs(
        self, palette: ArrayLike, *, order: Order = "wxyz"
    ) -> tuple[F32, Optional[F32]]:
        """Kavan's dual-quaternion linear blending: ``palette`` ``(n_joints, 8)`` dual
        quaternions, or ``(n_joints, 4, 4)`` matrices (rotation times a uniform scale; a
        reflection or non-uniform scale is a ``ValueError`` naming the joint)."""

class IkResult:
    """The outcome of ``Chain.ik``: for one target, scalars (and ``q`` ``(n,)``); for ``m``
    targets, arrays of ``m`` (and ``q`` ``(m, n)``). A solve that does not converge is no
    error: ``success`` is False and ``q`` is the best configuration found."""

    q: F64
    """The joint values, within the limits."""
    success: Union[bool, npt.NDArray[np.bool_]]
    """Both errors within the tolerances."""
    iterations: Union[int, npt.NDArray[np.int64]]
    """FK + Jacobian evaluations spent, over all attempts."""
    restarts: Union[int, npt.NDArray[np.int64]]
    """Restarts from random configurations within the limits."""
    position_error: Union[float, F64]
    """Distance of the tip from the target (metres)."""
    rotation_error: Union[float, F64]
    """Angle of the tip's rotation from the target's (radians, in [0, pi])."""

class Chain:
    """A serial robot arm (``dualquat::kinematics::Chain``): joints from the base, each with a
    screw axis in the base frame at home, limits and a name, and the tip's home pose ``M``,
    so that ``T(q) = exp(S1 q1) ... exp(Sn qn) M`` (Lynch & Park's space product of
    exponentials, modern_robotics' ``FKinSpace``).

    Build it with ``Chain.from_urdf`` or ``Chain.from_screws``. Joint values are radians
    (revolute, continuous, helical) or metres (prismatic): one configuration ``(n,)`` or a
    batch ``(m, n)``. Poses are unit dual quaternions ``(8,)`` / ``(m, 8)`` in ``order``
    (``dualquat.to_matrix`` gives the 4x4). Twists and Jacobian rows are ``[wx, wy, wz, vx,
    vy, vz]`` (angular first, modern_robotics' order). float64 batches run the crate's f64
    code split across ``num_threads()`` threads; a float32 ``(m, n)`` batch of ``fk`` and
    ``jacobian_space`` runs its f32 SIMD batch kernel and returns float32 (a few f32 ulps
    times the chain's size from the f64 values). The GIL is released around every call.
    Errors: ``ValueError`` with the crate's message (naming the joint, link or argument);
    ``FileNotFoundError`` / ``PermissionError`` / ``OSError`` for a URDF file.
    """

    @staticmethod
    def from_urdf(
        source: Union[str, PathLike[str]],
        base: Optional[str] = None,
        tip: Optional[str] = None,
    ) -> "Chain":
        """The chain from ``base`` to ``tip`` of a URDF: ``source`` a path, or the XML text
        itself (a str starting with ``<`` after blanks). ``base`` defaults to the root link,
        ``tip`` to the one deepest link below it (several are an error naming them). Fixed
        joints fold into the next link; revolute, continuous and prismatic joints become the
        chain's joints with the URDF's limits; mimic, floating and planar joints on the chain
        are refused."""
    @staticmethod
    def from_screws(
        home: ArrayLike,
        screws: ArrayLike,
        *,
        lower: Optional[ArrayLike] = None,
        upper: Optional[ArrayLike] = None,
        names: Optional[list[str]] = None,
        kinds: Optional[list[Literal["revolute", "continuous", "prismatic", "helical"]]] = None,
        order: Order = "wxyz",
    ) -> "Chain":
        """The chain of ``screws`` ``(n, 6)`` (one row ``[w, v]`` a joint, in the base frame at
        home: modern_robotics' ``Slist.T``) with the tip at ``home`` at q = 0 (a dual
        quaternion ``(8,)`` in ``order``, or a rigid ``(4, 4)`` matrix: modern_robotics'
        ``M``). ``lower`` / ``upper``: a number or one a joint (default -inf / +inf). ``kinds``
        default from each screw: ``w = 0`` prismatic (``|v| = 1``), ``w . v = 0`` revolute
        (continuous with both limits infinite), else helical of pitch ``w . v``; ``|w| = 1``
        within 1e-9. ``names`` default ``joint1`` ... ``jointn``."""
    @property
    def dof(self) -> int:
        """The number of joints."""
    def __len__(self) -> int: ...
    @property
    def joint_names(self) -> list[str]:
        """Joint names, from the base."""
    @property
    def joint_kinds(self) -> list[str]:
        """Joint types: "revolute", "continuous", "prismatic" or "helical"."""
    @property
    def lower(self) -> F64:
        """Lower limits ``(n,)`` (-inf for continuous joints)."""
    @property
    def upper(self) -> F64:
        """Upper limits ``(n,)``."""
    @property
    def base_link(self) -> str:
        """The base link's name."""
    @property
    def tip_link(self) -> str:
        """The tip link's name."""
    @property
    def link_names(self) -> list[str]:
        """Each joint's child link, from the base."""
    def home(self, *, order: Order = "wxyz") -> F64:
        """The tip's pose at q = 0, ``(8,)``."""
    def space_screws(self) -> F64:
        """Screw axes in the base frame at home, ``(n, 6)`` (``Slist.T``)."""
    def body_screws(self) -> F64:
        """Screw axes in the tip frame at home, ``(n, 6)`` (``Blist.T``)."""
    def fk(self, q: ArrayLike, *, order: Order = "wxyz") -> npt.NDArray[np.floating]:
        """The tip pose: ``(n,)`` -> ``(8,)``, ``(m, n)`` -> ``(m, 8)``. Limits are not
        applied (see ``clamp``); NaN gives NaN."""
    def link_frames(self, q: ArrayLike, *, order: Order = "wxyz") -> F64:
        """Every joint's child link pose: ``(n,)`` -> ``(n, 8)``, ``(m, n)`` -> ``(m, n,
        8)``."""
    def jacobian_space(self, q: ArrayLike) -> npt.NDArray[np.floating]:
        """The space Jacobian (``JacobianSpace``): ``(6, n)`` or ``(m, 6, n)``; column ``i`` is
        joint ``i``'s screw axis at ``q`` in the base frame."""
    def jacobian_body(self, q: ArrayLike) -> F64:
        """The body Jacobian (``JacobianBody``): ``(6, n)`` or ``(m, 6, n)``, float64."""
    def clamp(self, q: ArrayLike) -> F64:
        """``q`` clamped to the limits, same shape."""
    def within_limits(self, q: ArrayLike) -> Union[bool, npt.NDArray[np.bool_]]:
        """Whether each configuration is within the limits."""
    def random_configurations(self, m: int, *, seed: int = 1) -> F64:
        """``(m, n)`` configurations drawn uniformly within the limits (continuous joints in
        [-pi, pi)) by the crate's seeded generator."""
    def ik(
        self,
        target: ArrayLike,
        *,
        seed: Optional[ArrayLike] = None,
        position_tolerance: float = 1e-6,
        rotation_tolerance: float = 1e-6,
        max_iterations: int = 1000,
        attempt_iterations: int = 40,
        max_time: Optional[float] = 0.1,
        min_damping: float = 1e-9,
        random_seed: int = 1,
        order: Order = "wxyz",
    ) -> IkResult:
        """The joint values that put the tip at ``target``: one pose (a dual quaternion
        ``(8,)`` in ``order`` or a rigid ``(4, 4)`` matrix) or ``m`` of them (``(m, 8)`` /
        ``(m, 4, 4)``, solved across ``num_threads()`` threads). Levenberg-Marquardt on the
        pose error as a twist, every step clamped to the limits, restarting from random
        configurations within them when an attempt stalls (after ``attempt_iterations``), until
        both tolerances (metres, radians) are met or ``max_iterations`` (over all attempts)
        or ``max_time`` seconds (per target; None: no limit) run out. ``seed``: the first
        attempt's configuration, ``(n,)`` for every target or ``(m, n)`` (default: the middle
        of each joint's range); ``random_seed`` seeds the restarts (target ``i`` mixes in
        ``i``, so a batch gives the same results however it is split). ``min_damping``: the
        least damping (m^2)."""
