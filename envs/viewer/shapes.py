"""MuJoCo geoms as meshcat geometries: one shape per geom type, posed in its body's frame."""

from __future__ import annotations

import math

import meshcat.geometry as mg
import mujoco
import numpy as np

GT = mujoco.mjtGeom
PLANE_THICKNESS_M = 0.002  # a plane is drawn as a thin slab whose top face is the plane [m]
INFINITE_PLANE_HALF_SIZE_M = 10.0  # half side drawn for a MuJoCo plane of size 0 (infinite) [m]
CAPSULE_SEGMENTS_AROUND = 12
CAPSULE_RINGS_PER_CAP = 4
_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # R_x(+90 deg): three's y -> z


def pose_matrix(pos_m, quat_wxyz) -> np.ndarray:
    """4x4 homogeneous transform from a position [m] and a MuJoCo (w, x, y, z) quaternion."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, np.asarray(quat_wxyz, dtype=float))
    out = np.eye(4)
    out[:3, :3] = rot.reshape(3, 3)
    out[:3, 3] = pos_m
    return out


def surface_of_revolution(profile_rz_m: np.ndarray, segments_around: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and outward-wound triangles of the surface swept by (radius, z) points, top to bottom, about z."""
    angles = np.linspace(0.0, 2 * math.pi, segments_around, endpoint=False)
    r, z = profile_rz_m[:, :1], profile_rz_m[:, 1:]
    verts = np.stack([r * np.cos(angles), r * np.sin(angles), np.broadcast_to(z, r.shape[:1] + angles.shape)], -1)
    ring, around = np.meshgrid(np.arange(len(profile_rz_m) - 1), np.arange(segments_around), indexing="ij")
    a = ring * segments_around + around
    b = ring * segments_around + (around + 1) % segments_around
    c, d = a + segments_around, b + segments_around
    faces = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)])
    return verts.reshape(-1, 3), faces


def capsule_mesh(radius_m: float, half_length_m: float) -> mg.TriangularMeshGeometry:
    """A capsule along z (three.js r129, meshcat's renderer, has no capsule primitive)."""
    polar = np.linspace(0.0, math.pi / 2, CAPSULE_RINGS_PER_CAP + 1)
    top = np.stack([radius_m * np.sin(polar), half_length_m + radius_m * np.cos(polar)], -1)
    bottom = np.stack([radius_m * np.cos(polar), -half_length_m - radius_m * np.sin(polar)], -1)
    verts, faces = surface_of_revolution(np.concatenate([top, bottom]), CAPSULE_SEGMENTS_AROUND)
    return mg.TriangularMeshGeometry(verts, faces)


def _mesh(model: mujoco.MjModel, geom_id: int) -> mg.TriangularMeshGeometry:
    mesh_id = model.geom_dataid[geom_id]
    v0, nv = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
    f0, nf = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
    return mg.TriangularMeshGeometry(model.mesh_vert[v0:v0 + nv], model.mesh_face[f0:f0 + nf])


def geom_shape(model: mujoco.MjModel, geom_id: int) -> tuple[mg.Geometry, np.ndarray] | None:
    """(meshcat geometry, its 4x4 pose in the body frame) for a geom, or None for types not drawn (hfield, sdf)."""
    kind, size = model.geom_type[geom_id], model.geom_size[geom_id]
    pose = pose_matrix(model.geom_pos[geom_id], model.geom_quat[geom_id])
    if kind == GT.mjGEOM_BOX:
        return mg.Box(2 * size), pose
    if kind == GT.mjGEOM_SPHERE:
        return mg.Sphere(size[0]), pose
    if kind == GT.mjGEOM_ELLIPSOID:
        return mg.Ellipsoid(size), pose
    if kind == GT.mjGEOM_CAPSULE:
        return capsule_mesh(size[0], size[1]), pose
    if kind == GT.mjGEOM_CYLINDER:
        return mg.Cylinder(2 * size[1], radius=size[0]), pose @ _Y_TO_Z
    if kind == GT.mjGEOM_PLANE:
        half_m = [s if s > 0 else INFINITE_PLANE_HALF_SIZE_M for s in size[:2]]
        slab = np.eye(4)
        slab[2, 3] = -PLANE_THICKNESS_M / 2
        return mg.Box([2 * half_m[0], 2 * half_m[1], PLANE_THICKNESS_M]), pose @ slab
    if kind == GT.mjGEOM_MESH:
        return _mesh(model, geom_id), pose
    return None
