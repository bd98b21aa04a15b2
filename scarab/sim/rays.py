"""Sensing by ray casting: 8 IR proximity rays and 8 ambient light sensors per robot."""
from __future__ import annotations

import math


from .physics import SimRobot, Simulation
from .query import Queries
from .sensors import ir_range, ir_response, light_reading, noisy_reading


class RobotSensors:
    """Precomputed sensor geometry and response for one robot in one simulation."""

    def __init__(self, sim: Simulation, robot: SimRobot) -> None:
        self.sim, self.robot = sim, robot
        cfg = robot.cfg.ir
        self.cfg = cfg
        self.radius = robot.cfg.radius_mm
        self.pos = [math.radians(g) for g in cfg.positions_deg]
        self.dirs = [math.radians(d) for d in cfg.directions_deg]
        if cfg.rays == 1:
            self.offsets = [0.0]
        else:
            half = math.radians(cfg.cone_deg) / 2
            self.offsets = [-half + 2 * half * k / (cfg.rays - 1) for k in range(cfg.rays)]
        self.range = ir_range(cfg)
        self.response = ir_response(cfg)
        # no ray reaches further than this from the centre: a cheap test clears all eight
        self.reach = self.radius + self.range
        self.q: Queries = sim.queries
        # body frame: each sensor's position and its rays' end offsets (range long)
        self._local = [((self.radius * math.cos(g), self.radius * math.sin(g)),
                        [(self.range * math.cos(d + o), self.range * math.sin(d + o)) for o in self.offsets])
                       for g, d in zip(self.pos, self.dirs)]

    def distances(self) -> list[float | None]:
        """Noiseless distance (mm) each IR sensor sees, None when nothing is in range."""
        q, filt, rng = self.q, self.robot.query_filter, self.range
        body = self.robot.body
        x, y = body.position
        if not q.anything_within((x, y), self.reach, filt):
            return [None] * 8
        a = body.angle
        ca, sa = math.cos(a), math.sin(a)
        out: list[float | None] = []
        # rotate the precomputed body-frame geometry once per sensor instead of calling trig
        for (px, py), rays in self._local:
            sx, sy = x + ca * px - sa * py, y + sa * px + ca * py
            best = None
            for dx, dy in rays:
                alpha = q.ray((sx, sy), (sx + ca * dx - sa * dy, sy + sa * dx + ca * dy), filt)
                if alpha is not None and (best is None or alpha * rng < best):
                    best = alpha * rng
            out.append(best)
        return out

    def infrared(self) -> list[int]:
        """The eight proximity readings 0..max_reading, with the robot's seeded noise."""
        resp, cfg, rng = self.response, self.cfg, self.robot.rng_ir
        if cfg.noise_floor:
            return [noisy_reading(0.0 if d is None else resp(d), cfg, rng) for d in self.distances()]
        # without a noise floor nothing in range reads exactly 0 and draws no noise
        return [0 if d is None else noisy_reading(resp(d), cfg, rng) for d in self.distances()]

    def light(self) -> list[int]:
        """The eight ambient light readings: cosine-weighted, inverse-square, shadowed by walls."""
        cfg = self.robot.cfg.light
        body = self.robot.body
        x, y = body.position
        a = body.angle
        q, filt = self.q, self.robot.query_filter
        out = []
        for g, d in zip(self.pos, self.dirs):
            sx, sy = x + self.radius * math.cos(a + g), y + self.radius * math.sin(a + g)
            ux, uy = math.cos(a + d), math.sin(a + d)
            e = 0.0
            for lx, ly, power in self.sim.lights:
                dx, dy = lx - sx, ly - sy
                dist = max(math.hypot(dx, dy), 1.0)
                cos = (dx * ux + dy * uy) / dist
                if cos <= 0:
                    continue
                if cfg.shadows and q.ray((sx, sy), (lx, ly), filt) is not None:
                    continue
                e += power * cos / (dist / 1000.0) ** 2
            out.append(light_reading(e, cfg, self.robot.rng_light))
        return out


__all__ = ["RobotSensors"]
