"""Compiled (numba) kernels of the rod model: arrays in, arrays out.

Nothing here is public API: the analyses reach these kernels through
:class:`pcmkit.engine.Engine`, which passes the robot as one typed structure
(:class:`pcmkit.engine.data.RobotData`). The plain-NumPy twin of the kernels lives in
:mod:`pcmkit.rod.reference`; ``tests/unit/test_kernels.py`` checks that both agree.

Modules, by subject (each imports only the ones above it)::

    _base        numba options, layout constants, status and actuator codes, copies
    linalg       small products, the LU of the Newton loop, a 3 x 3 inverse, polar factor
    rotations    quaternions and rotation matrices in scalar code
    state        the rod equations and their RK4 integration (one rod, batches, shapes)
    variational  RK4 tangent stages, a segment's transition matrix
    condense     the whole robot: base frames, tip and balance rows, residual, condensed J
    newton       the compiled Newton loop, the solution summary, the sensitivity solve
    predict      predicted starts of warm solves
    svd          singular values of small dense matrices

State layout (one rod cross-section, 13 floats, SI units, global frame)::

    y[0:3]   p   centre-line position                      m
    y[3:7]   q   orientation, unit quaternion (w, x, y, z)  -
    y[7:10]  n   internal force  (part beyond s on part before s)  N
    y[10:13] m   internal moment (same convention)          N m

Rod parameters ``prm`` (10 floats)::

    prm[0:3]  1/EI, 1/EI, 1/GJ          (inverse bending/torsion stiffness)
    prm[3:6]  1/GA, 1/GA, 1/EA          (inverse shear/extension stiffness; Cosserat only)
    prm[6:9]  f, distributed force per unit length (self-weight), N/m
    prm[9]    0 = Kirchhoff (inextensible, unshearable), 1 = Cosserat (shear + extension)

Perturbation coordinates ``xi`` of a state (12 floats): ``dp`` (3), ``dtheta`` (3, a rotation
vector in the *body* frame: q -> q (x) exp(dtheta/2)), ``dn`` (3), ``dm`` (3). A segment's
transition matrix ``Phi`` is 12 x 13: rows are xi at the segment end, columns xi at its start
plus one last column, the derivative with respect to the segment length.

Equations (docs/model.md section 2.1: Kirchhoff with the moment m as state; Cosserat adds v)::

    u  = K_BT^-1 R^T m,   v = e3 (Kirchhoff) or K_SE^-1 R^T n + e3 (Cosserat)
    p' = R v,   q' = 1/2 q (x) [0, u],   n' = -f,   m' = -p' x n
"""

from __future__ import annotations

from ._base import (  # noqa: F401
    _JIT,
    CLAMPED,
    FREE_TWIST,
    KB,
    KIND_FEED,
    KIND_LINEAR,
    KIND_ROTARY,
    MODE_FRESH,
    MODE_RESIDUAL,
    MODE_STORED,
    N_PRM,
    N_STATE,
    N_XI,
    SPHERICAL,
    ST_BAD_LENGTH,
    ST_CONVERGED,
    ST_LINE_SEARCH,
    ST_MAX_ITER,
    ST_MAX_JAC,
    ST_NOT_FINITE,
    ST_SINGULAR,
    ST_STALLED,
    _copy1,
    _copy2,
    _copy3,
)
from .condense import (  # noqa: F401
    _XY,
    _XYZ,
    _Z,
    _alignment_rows,
    _body_moment_rows,
    _node_defect,
    _tip_products,
    _tip_rows,
    base_frames,
    robot_linearize,
    robot_update,
)
from .linalg import (  # noqa: F401
    POLAR_ITERATIONS,
    _chain_mm,
    _chain_mv,
    _mm,
    _mv,
    _polar,
    _small_inverse,
    lu_factor,
    lu_solve,
)
from .newton import (  # noqa: F401
    CHORD_MAX_STEPS,
    _chord_too_slow,
    _eval_into,
    chord_too_slow,
    newton_solve,
    sensitivity_solve,
    solution_summary,
)
from .predict import (  # noqa: F401
    extrapolation_weights,
    predict_state,
)
from .rotations import (  # noqa: F401
    _left_jacobian_inv,
    _quat_log_s,
    _rot,
    _rot_log,
    _rotation_step,
    cross,
    quat_exp,
    quat_log,
    quat_mul,
    quat_to_rot,
)
from .state import (  # noqa: F401
    _SR_E,
    _SR_F,
    _SR_H,
    _SR_K,
    SBLOCK,
    SROWS,
    _batch_class,
    _batch_is_general,
    _batch_pack,
    _batch_run,
    _batch_run_ch,
    _batch_run_gen,
    _batch_run_kh,
    _batch_unpack,
    _f,
    _fc,
    _fk,
    _fs,
    _integrate_batch,
    _step_size,
    integrate,
    rod_rhs,
    rod_shapes,
    rod_stresses,
)
from .svd import (  # noqa: F401
    _SV_EPS,
    _SV_FLOOR,
    _SV_PIVMIN,
    SV_LANES,
    _sv_bidiag,
    _sv_counts,
    _sv_counts_newton,
    _sv_counts_newton4,
    _sv_extreme_pair,
    _sv_laguerre,
    _sv_load,
    _sv_multisection,
    _sv_prepare,
    _sv_qd_dstep,
    _sv_qd_step,
    sv_all,
    sv_extremes,
    sv_work_size,
)
from .variational import (  # noqa: F401
    KBLOCK,
    KSA,
    KST,
    KSU,
    KSW,
    KWORK,
    _closed_length_column,
    _kh_extract,
    _kh_init,
    _kh_layout,
    _kstage0,
    _kstage1,
    _kstage1b,
    _kstage2,
    _make_kstage,
    _phi_reset,
    _phi_rotation_rows,
    _rigid_rotation_column,
    _rigid_rotation_columns,
    _scaling_length_column,
    _stage,
    _transition,
    _transition_kh,
    _transition_ws,
    integrate_with_transition,
)
