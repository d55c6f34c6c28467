"""Differentiable, batched forward kinematics of an :class:`~pdmission.model.arm.Arm` in torch.

Same convention as ``Arm.fk`` (standard DH, T = Rz(θ + offset) · Tz(d) · Tx(a) · Rx(α)), but only the
tool point is computed: it is carried from the last frame back to the base, one joint at a time, so each
joint costs a handful of element-wise operations instead of a 4×4 product. That keeps the swarm's
fitness (particles × samples forward-kinematics evaluations per iteration) cheap.
"""

from __future__ import annotations

import math

import torch

from pdmission import Arm


class TorchArm:
    """Tool-point forward kinematics in torch: ``fk(q)`` for ``q`` of shape (..., n) radians → (..., 3) mm."""

    def __init__(self, arm: Arm, device: str | torch.device = "cpu", dtype: torch.dtype = torch.float32) -> None:
        self.arm = arm
        self.device = torch.device(device)
        self.dtype = dtype
        self.n_joints = arm.n_joints
        # Python floats: multiplying a tensor by a float keeps its dtype and device.
        self._a = [float(row.a) for row in arm.dh]
        self._d = [float(row.d) for row in arm.dh]
        self._ca = [math.cos(math.radians(row.alpha)) for row in arm.dh]
        self._sa = [math.sin(math.radians(row.alpha)) for row in arm.dh]
        self._offset = [math.radians(row.offset) for row in arm.dh]

    def fk(self, q: torch.Tensor) -> torch.Tensor:
        """Tool-point positions in the base frame, mm; differentiable and batched over leading dimensions."""
        if q.shape[-1] != self.n_joints:
            raise ValueError(f"joint vectors have {q.shape[-1]} entries, the arm has {self.n_joints}")
        # Joint-major layout, so that each joint's slice is contiguous (no copy if q already is).
        theta = q.movedim(-1, 0)
        if any(self._offset):
            theta = theta + q.new_tensor(self._offset).reshape((-1,) + (1,) * (q.ndim - 1))
        ct, st = torch.cos(theta), torch.sin(theta)
        # The tool point expressed in frame i, carried down to frame i-1 by link i's transform.
        x = y = z = None
        for i in reversed(range(self.n_joints)):
            c, s = ct[i], st[i]
            if x is None:  # the origin of the last frame: (0, 0, 0)
                u = torch.full_like(c, self._a[i])
                v = torch.zeros_like(c)
                w = torch.full_like(c, self._d[i])
            else:
                u = x + self._a[i]
                v = self._ca[i] * y - self._sa[i] * z
                w = self._sa[i] * y + self._ca[i] * z + self._d[i]
            x, y, z = c * u - s * v, s * u + c * v, w
        return torch.stack([x, y, z], dim=-1)
