"""The reach envelopes drawn in the 3D view: a manikin arm's translucent shell and the
product's surface within it. A part of :class:`~workbench.render.scene_view.SceneView` (a
mixin: it reads the view's renderer, layout, results, mesh cache and actor groups)."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from workbench.core import grasps
from workbench.core.arm import Arm
from workbench.core.envelope import ReachEnvelope, reach_envelope
from workbench.render import actors

__all__ = ["ENVELOPE_GRASP_SIZE_M", "REACH_EDGE_M", "SceneEnvelopes", "cached_envelope"]

#: The grasp the reach envelope is drawn for: a 30 mm handle in a power grip, the
#: ``Arm.from_anthropometry`` default.
ENVELOPE_GRASP_SIZE_M = 0.015


@lru_cache(maxsize=32)
def _envelope_for(upper_arm_m: float, forearm_m: float, hand_length_m: float,
                  hand_breadth_m: float, side: str) -> ReachEnvelope:
    arm = Arm(upper_arm_m=upper_arm_m, forearm_m=forearm_m,
              hand2grasp=grasps.hand2grasp("cylindrical", ENVELOPE_GRASP_SIZE_M,
                                           hand_length_m, hand_breadth_m),
              side=side, hand_length_m=hand_length_m, hand_breadth_m=hand_breadth_m)
    return reach_envelope(arm)


def cached_envelope(anthropometry, side: str) -> ReachEnvelope:
    """The reach envelope of a manikin's arm holding a 30 mm handle (cached per body)."""
    a = anthropometry
    return _envelope_for(float(a.upper_arm_m), float(a.forearm_m), float(a.hand_length_m),
                         float(a.hand_breadth_m), side)


#: The longest edge of a part's mesh where its surface within a reach envelope is drawn
#: (m): a cabinet's front is two triangles, whose corners are all out of reach while its
#: middle is within it; split to this, the reached region's edge is within 2 cm.
REACH_EDGE_M = 0.04


def _fine_enough(vertices, faces) -> tuple[np.ndarray, np.ndarray]:
    """A part's mesh with no edge longer than :data:`REACH_EDGE_M` (trimesh's midpoint
    subdivision of the long ones only), for the reached region's outline."""
    import trimesh

    v, f = np.asarray(vertices, dtype=float), np.asarray(faces)
    if len(f) == 0:
        return v, f
    edges = np.linalg.norm(v[f] - v[np.roll(f, 1, axis=1)], axis=2)
    if edges.max() <= REACH_EDGE_M:
        return v, f
    return trimesh.remesh.subdivide_to_size(v, f, max_edge=REACH_EDGE_M, max_iter=12)


class SceneEnvelopes:
    """The envelope groups of a :class:`~workbench.render.scene_view.SceneView`."""

    # -- envelopes --------------------------------------------------------------------------
    def set_reach_envelope(self, manikin_id: str, side: str, visible: bool = True) -> None:
        """Show or hide the reach envelope of a manikin's arm (built once per body, about
        a second, then cached)."""
        if side not in ("right", "left"):
            raise ValueError(f"side: must be 'right' or 'left', got {side!r}")
        self.results.manikin(manikin_id)  # KeyError if unknown
        if visible:
            self._envelopes.add((manikin_id, side))
            self._build_envelope(manikin_id, side)
        else:
            self._envelopes.discard((manikin_id, side))
            self._remove_group(("envelope", manikin_id, side))
        self._update_peeling()

    def _update_peeling(self) -> None:
        # the envelope's folds need translucency in depth order (see style_renderer)
        self.renderer.SetUseDepthPeeling(1 if self._envelopes else 0)

    def _build_envelope(self, manikin_id: str, side: str) -> None:
        """The envelope's translucent shell, and the product's surface within it drawn in
        its colour (what the hand reaches on the product)."""
        m = self.results.manikin(manikin_id)
        env = cached_envelope(m.anthropometry, side)
        s2w = m.shoulder2world(side)
        props = [actors.reach_envelope_actor(env, s2w)]
        w2s = np.linalg.inv(s2w)
        for part in self.layout.parts:
            if ("part", part.id) not in self._groups:
                continue  # not drawn (its mesh could not be had)
            v, faces = _fine_enough(*self._cache.arrays(part))
            inside = env.contains(v @ w2s[:3, :3].T + w2s[:3, 3])
            reached = actors.reachable_surface_actor(v, faces, inside)
            if reached is not None:
                props.append(reached)
        self._set_group(("envelope", manikin_id, side), props)

    def show_reach_preview(self, manikin_id: str, side: str) -> None:
        """Draw at once a light sphere of the arm's full reach about its shoulder, while
        its envelope is computed (:meth:`set_reach_envelope` replaces it)."""
        from workbench.core.arm import Arm

        m = self.results.manikin(manikin_id)
        arm = Arm.from_anthropometry(m.anthropometry, side=side)
        self._set_group(("envelope", manikin_id, side), [actors.reach_sphere_actor(
            m.shoulder2world(side)[:3, 3], arm.reach_m)])
