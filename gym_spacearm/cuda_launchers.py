"""The compiled step on a GPU: one CUDA thread per world, running :mod:`gym_spacearm.kernels`'
world functions, the same source the CPU launchers compile.

Importing this module imports numba's CUDA target; :mod:`gym_spacearm.launch` does so only for a
CUDA backend. The kernels take any array with ``__cuda_array_interface__`` (torch CUDA tensors, MuJoCo Warp's
arrays through ``wp.to_torch``). numba's CUDA target (the ``numba-cuda`` package of the ``gpu``
extra) compiles them the first time a CUDA backend steps; with ``NUMBA_ENABLE_CUDASIM=1`` numba's
CUDA simulator runs them on the CPU, thread by thread, which is how ``tests/test_cuda_launchers.py``
checks them against the CPU launchers on a machine without a GPU.
"""

from __future__ import annotations

import functools

import numba
from numba import cuda

from gym_spacearm import kernels as K

#: Threads per block of every launch.
THREADS_PER_BLOCK = 128


def blocks(n: int) -> int:
    """Blocks of :data:`THREADS_PER_BLOCK` threads that cover ``n`` worlds."""
    return (n + THREADS_PER_BLOCK - 1) // THREADS_PER_BLOCK


@functools.cache
def launchers():
    """The CUDA kernels ``(control, observe, settle, jacobian)``, compiled on first use."""
    from gym_spacearm.engine import CONTACT_POINT_SITES

    return _control_kernel(len(CONTACT_POINT_SITES)), _observe_kernel(), _settle_kernel(), _jacobian_kernel()


def _control_kernel(n_points: int):
    """:func:`gym_spacearm.kernels.world_control` and :func:`~gym_spacearm.kernels.world_air` per
    thread; ``n_points`` contact points (the scratch arrays' size, fixed when compiled)."""
    f64 = numba.float64

    @cuda.jit
    def control(actions, qpos, qvel, ctrl, site_xpos, cdof, subtree_com, xiquat, xfrc_applied, target_offset,
                target_velocity, frame, air_stokes, air_drag, air_wrench, arm_qadr, arm_dadr, arm_act, arm_range,
                finger_act, finger_dadr, finger_points, contact_sites, grip_root, obj_body, kc, dt, joint_mode,
                apply_control, apply_air):
        i = cuda.grid(1)
        if i >= actions.shape[0]:
            return
        if apply_control:
            jac, work = cuda.local.array((6, K.N_JOINTS), f64), cuda.local.array((6, 8), f64)
            dq, lead = cuda.local.array(K.N_JOINTS, f64), cuda.local.array(K.N_JOINTS, f64)
            offsets, slide = cuda.local.array((n_points, 3), f64), cuda.local.array(n_points, f64)
            K.world_control(i, actions, qpos, qvel, ctrl, site_xpos, cdof, subtree_com, target_offset,
                            target_velocity, arm_qadr, arm_dadr, arm_act, arm_range, finger_act, finger_dadr,
                            finger_points, contact_sites, grip_root, kc, dt, joint_mode, jac, work, dq, lead,
                            offsets, slide)
        if apply_air:
            K.world_air(i, xiquat, obj_body, K.col3(frame, i, K.OBJ_ANGVEL), K.col3(frame, i, K.OBJ_LINVEL),
                        air_stokes, air_drag, air_wrench, xfrc_applied)

    return control


def _observe_kernel():
    """:func:`gym_spacearm.kernels.world_frame` (and, with ``commit``, ``world_commit``) per thread."""

    @cuda.jit
    def observe(worlds, commit, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                bodies, object_start, hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks,
                geo_obs, geo_cols, geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high):
        i = cuda.grid(1)
        if i >= worlds.shape[0] or not worlds[i]:
            return
        K.world_frame(i, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, qpos,
                      contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale,
                      bodies, object_start, hold_origin, side, rc, frame, flags)
        if commit:
            K.world_commit(i, frame, hold_origin, target_offset, target_velocity, peaks, geo_obs, geo_cols,
                           geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high)

    return observe


def _settle_kernel():
    """:func:`gym_spacearm.kernels.world_settle` per thread."""

    @cuda.jit
    def settle(warnings, divergence_ids, qpos, qvel, actions, previous_action, stage, success_index, weights,
               term_columns, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com, sensordata, contact_sites,
               contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr, arm_low, arm_scale, bodies, object_start,
               hold_origin, side, rc, frame, flags, target_offset, target_velocity, peaks, geo_obs, geo_cols,
               geo_low, geo_high, tac_obs, tac_cols, tac_low, tac_high, builtin, success_latched, score_terms, out,
               bits):
        i = cuda.grid(1)
        if i >= qpos.shape[0]:
            return
        K.world_settle(i, warnings, divergence_ids, qpos, qvel, actions, previous_action, stage, success_index,
                       weights, term_columns, site_xpos, site_xquat, xpos, xquat, xipos, cvel, subtree_com,
                       sensordata, contact_sites, contact_bodies, pad_force_idx, gripper_force_idx, arm_qadr,
                       arm_low, arm_scale, bodies, object_start, hold_origin, side, rc, frame, flags, target_offset,
                       target_velocity, peaks, geo_obs, geo_cols, geo_low, geo_high, tac_obs, tac_cols, tac_low,
                       tac_high, builtin, success_latched, score_terms, out, bits)

    return settle


def _jacobian_kernel():
    """:func:`gym_spacearm.kernels.world_jacobian` per thread."""

    @cuda.jit
    def jacobian(site_xpos, cdof, subtree_com, arm_dadr, site, root, out):
        i = cuda.grid(1)
        if i < out.shape[0]:
            K.world_jacobian(i, site_xpos, cdof, subtree_com, arm_dadr, site, root, out[i])

    return jacobian
