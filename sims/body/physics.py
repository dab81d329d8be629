"""The physics body: a humanoid in MuJoCo that walks the plans of a reduced episode.

Per MPC sample (0.1 s) the whole-body IK runs 20 ticks of 5 ms on its own Pinocchio model;
each tick's configuration goes to MuJoCo's position servos for 5 physics steps of 1 ms, and
the pedestrians (mocap capsules) move to their true positions. The MPC re-plans on the
reduced model exactly as in a reduced episode, so the episode also carries the reduced
model's verdict of the same plans.

The IK's CoM target is the plan's CoM (with ``dynamics_filter``, corrected for the body's
angular momentum), fed back by the stabiliser: ``dcm``, DCM feedback from MuJoCo's CoM state
(``crowdwalk.wbc.stabilizer.dcm``); ``full``, the stabiliser on the robot's own sensors with
the IK re-anchored on the measured soles (``crowdwalk.sims.body.balance``). When the plan
stops, the CoM reference departs from the plan's (``crowdwalk.wbc.standing``). The CoM error
is measured against this reference.

The verdict records the first pedestrian contact (``standing_at_contact``,
``plan_at_rest_at_contact``). The body fell when its base drops below ``fall_height_m``, its
base tilts past ``max_tilt_rad`` or a robot geom other than the soles touches the floor; it
diverged when the state is not finite or explodes. Either ends its walk.
"""

from __future__ import annotations

import math
import time

import mujoco
import numpy as np

from crowdwalk.models.description import TALOS, RobotDescription
from crowdwalk.models.mapping import JointMap
from crowdwalk.models.mujoco_model import MujocoRobot, build
from crowdwalk.models.pedestrians import place, robot_contacts
from crowdwalk.models.pinocchio_model import load
from crowdwalk.models.posture import walking_posture
from crowdwalk.planner.gait import BOTH
from crowdwalk.planner.lipm import cop
from crowdwalk.planner.params import RobotProfile
from crowdwalk.planner.plan import PlanPreview, SupportPhase
from crowdwalk.sims.body.balance import BalanceLoop
from crowdwalk.sims.body.ground import GroundContacts
from crowdwalk.sims.body.log import BodyLog, verdict_of
from crowdwalk.sims.body.settings import FullBodySettings
from crowdwalk.sims.body.soles import convex_hull, polygon_margin, rectangle_margin, sole_corners
from crowdwalk.sims.episode.results import BodyVerdict
from crowdwalk.sims.scenario.crowd import Crowd
from crowdwalk.wbc.dynamics_filter import DynamicsFilter
from crowdwalk.wbc.ik import IkError
from crowdwalk.wbc.stabilizer import DcmStabilizer
from crowdwalk.wbc.standing import StandingReference
from crowdwalk.wbc.tracker import WholeBodyTracker


class PhysicsBody:
    """The humanoid in MuJoCo that walks the plans of a reduced episode (a ``Body``).

    ``sigma0_m`` is the separation the plans keep between the CoM and every person [m]; the
    verdict says whether the measured CoM kept it too.
    """

    def __init__(self, profile: RobotProfile, crowd: Crowd, sample_s: float,
                 sigma0_m: float, settings: FullBodySettings | None = None,
                 desc: RobotDescription = TALOS) -> None:
        self.settings = s = settings or FullBodySettings()
        self.profile = profile
        self.crowd = crowd
        self.sigma0_m = sigma0_m
        self.robot = load(desc)
        q_walk = walking_posture(self.robot, profile.com_height_m)
        self.tracker = WholeBodyTracker(self.robot, profile, q_walk, s.ik, s.set_down_bound_s,
                                        s.swing_bump_order)
        self.mj: MujocoRobot = build(desc, pedestrians=crowd.size, physics=s.physics)
        self.m = self.mj.model
        self.d = self.mj.data()
        self.jmap = JointMap(self.robot.model, self.mj)
        self.ground = GroundContacts(self.m, self.mj.floor_geom, self.mj.sole_geoms,
                                     self.mj.robot_geoms)
        self.root = mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, desc.root_link)
        self.sole_bodies = [mujoco.mj_name2id(self.m, mujoco.mjtObj.mjOBJ_BODY, n)
                            for n in (desc.left_sole, desc.right_sole)]
        self.omega = profile.omega
        self.stabilizer = DcmStabilizer(profile.omega, s.dcm) if s.stabilizer == "dcm" else None
        self.dynamics_filter = (DynamicsFilter(self.tracker, sample_s) if s.uses_dynamics_filter
                                else None)
        #: (previous, new, new - previous) servo targets when they are interpolated within
        #: a tick.
        self._ramp = None
        self.balance = (BalanceLoop(self.mj, self.jmap, self.robot, desc, self.tracker.q0,
                                    profile.omega, s.ik.dt_s, s.gains)
                        if s.stabilizer == "full" else None)
        self.q_ik = self.tracker.q0.copy()
        self._c_cmd = np.array([0.0, 0.0, profile.com_height_m])
        self.steps_per_tick = round(s.ik.dt_s / s.physics.timestep_s)
        self.ticks_per_sample = round(sample_s / s.ik.dt_s)
        self._contact_start: list[np.ndarray | None] = [None, None]
        self._soles_down = (True, True)  # after the last tick
        self._targets_down = True  # the IK's last targets put both soles down
        self._zmp_now: np.ndarray | None = None  # the measured ZMP after the last tick
        self._stance = BOTH  # the plan's stance side in the previous sample
        self._flew = [False, False]  # each sole left the floor since its last landing
        self._landing: tuple[int, tuple[float, float]] | None = None  # stance to measure
        self._plan_at_rest = False
        self.standing = StandingReference((profile.foot_length_m, profile.foot_width_m),
                                          s.standing_rate, s.captures_on_real_sole,
                                          s.rest_offset_bound_m)
        self._nearest_person_m = float("inf")
        self._ticks = 0
        self._frame_every = s.frame_every
        self._bad_warnings = np.array([int(w) for w in (mujoco.mjtWarning.mjWARN_BADQPOS,
                                                        mujoco.mjtWarning.mjWARN_BADQVEL,
                                                        mujoco.mjtWarning.mjWARN_BADQACC)])
        self.log = BodyLog()
        self._reset()
        if s.interpolates_servos:
            self._ramp = (self.d.ctrl.copy(), self.d.ctrl.copy(), np.zeros_like(self.d.ctrl))
        self.ended: str | None = None  # "fell" or "diverged"
        self.message: str | None = None
        self.wall = {"physics": 0.0, "ik": 0.0}

    # -- set-up -----------------------------------------------------------------------------
    def _reset(self) -> None:
        m, d = self.m, self.d
        self.jmap.q_to_mujoco(self.q_ik, d.qpos)
        self._send(self.q_ik)
        if self.crowd.size:
            place(d, self.mj.pedestrian_mocap, self.crowd.positions_m)
        mujoco.mj_forward(m, d)
        for _ in range(round(self.settings.settle_s / m.opt.timestep)):
            mujoco.mj_step(m, d)
        self._measured = self.com_state()
        self._record_sample()  # row 0 of the trace: the state at t = 0

    def _send(self, q: np.ndarray) -> None:
        self.d.ctrl[self.mj.actuator_of_joint] = q[self.jmap.pin_q]

    # -- measurements -----------------------------------------------------------------------
    def com_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured CoM ``(3,)`` [m] and CoM velocity ``(3,)`` [m/s]."""
        mujoco.mj_subtreeVel(self.m, self.d)
        return self.d.subtree_com[self.root].copy(), self.d.subtree_linvel[self.root].copy()

    # -- one MPC sample ---------------------------------------------------------------------
    def advance(self, t_s: float, x: np.ndarray, u: np.ndarray, phase: SupportPhase,
                plan_at_rest: bool, preview: PlanPreview | None = None) -> str | None:
        """Walk the sample ``[t_s, t_s + T]``; returns "fell" or "diverged" to end it."""
        if self.ended:
            return self.ended
        s, tr, d, m = self.settings, self.tracker, self.d, self.m
        dt, w = tr.dt_s, self.omega
        self._plan_at_rest = plan_at_rest
        plan_com, plan_vel = tr.plan_at_ticks(x, u, self.ticks_per_sample)
        single = phase.side != BOTH
        if single and phase.side != self._stance and self._flew[phase.side]:
            self._landing = (phase.side, phase.centre_m)  # a foot that swung lands here
        self._stance = phase.side
        plan_cop = cop(x, w)  # the plan's CoP at t_s; it moves at u [m/s]
        balance = self.balance
        if balance is not None:  # the navigation stack's localisation, once a sample
            balance.localise(d.qpos[:2])
        dfilter = self.dynamics_filter
        if dfilter is not None and preview is not None:
            # The plan over and both soles down: the body's targets stand still.
            dfilter.update(t_s, preview, self.standing.offset_m, self.q_ik,
                           plan_at_rest and self._targets_down)
        plan_dcm = plan_com + plan_vel / w
        c_cmd = self._c_cmd  # (3,): the IK's CoM target; its height is the profile's
        for i in range(self.ticks_per_sample):
            t = t_s + (i + 1) * dt
            c_ref = plan_com[i] + self.standing.offset_m
            dcm_ref = plan_dcm[i] + self.standing.offset_m + self.standing.rate_mps / w
            if dfilter is not None:
                shift, rate = dfilter.correction(t)
                c_ref = c_ref + shift
                dcm_ref = dcm_ref + shift + rate / w
            c_cmd[:2] = c_ref
            heights = None
            if balance is not None:
                p_ref = plan_cop + (i + 1) * dt * u + self.standing.offset_m
                c_cmd[:2], heights = balance.command(c_ref, dcm_ref, p_ref, tr.feet, self.q_ik)
            elif self.stabilizer is not None:
                com, vel = self._measured  # after the previous tick's physics steps
                c_cmd[:2] += self.stabilizer.correction(dcm_ref, com, vel)
            w0 = time.perf_counter()
            try:
                feet = tr.set_targets(t, c_cmd, phase, plan_com_m=c_ref, heights_m=heights)
                self.q_ik, _ = tr.ik.step(self.q_ik, t)
            except IkError as e:
                return self._end("diverged", f"IK failed: {e}", t)
            self._targets_down = feet.left_contact and feet.right_contact
            if balance is not None:
                balance.targets_set(feet)
            self.standing.update(dt, plan_com[i], plan_dcm[i], feet, phase, plan_at_rest,
                                 self._real_sole(phase.side))
            w1 = time.perf_counter()
            self._send(self.q_ik if balance is None else balance.joint_targets(self.q_ik))
            t_tick = t - dt
            if s.push is not None:
                on = s.push.time_s - 1e-9 <= t_tick < s.push.time_s + s.push.duration_s - 1e-9
                d.xfrc_applied[self.root, :3] = s.push.force_n if on else 0.0
            scan = self.crowd.size and self._nearest_person_m < s.contact_scan_m
            if scan or self._ramp is not None or balance is not None:
                ramp = self._ramp
                if ramp is not None:  # the servo targets interpolated at the physics rate
                    ramp[1][:] = d.ctrl
                    np.subtract(ramp[1], ramp[0], out=ramp[2])
                for step in range(1, self.steps_per_tick + 1):
                    if scan:  # the crowd moves every step
                        place(d, self.mj.pedestrian_mocap,
                              self.crowd.at(t_tick + (step - 1) * m.opt.timestep))
                    elif step == 1 and self.crowd.size:
                        place(d, self.mj.pedestrian_mocap, self.crowd.at(t_tick))
                    if ramp is not None:
                        np.multiply(ramp[2], step / self.steps_per_tick, out=d.ctrl)
                        d.ctrl += ramp[0]
                    mujoco.mj_step(m, d)
                    if balance is not None:
                        balance.accumulate(d)
                    if scan:
                        self._pedestrian_contacts(t_tick + step * m.opt.timestep)
                if ramp is not None:
                    ramp[0][:] = ramp[1]
            else:  # nobody can touch the robot, and one servo target for the tick
                if self.crowd.size:
                    place(d, self.mj.pedestrian_mocap, self.crowd.at(t_tick))
                mujoco.mj_step(m, d, self.steps_per_tick)
            w2 = time.perf_counter()
            self.wall["ik"] += w1 - w0
            self.wall["physics"] += w2 - w1
            verdict = self._check(t, c_ref)
            if verdict:
                return verdict
            down = self._soles_down
            if (single and self._zmp_now is not None and down[phase.side]
                    and not down[1 - phase.side]):
                # Single support in the plan and on the floor: the ZMP is on the stance sole.
                self.log.zmp_error.append(self._zmp_now - (plan_cop + (i + 1) * dt * u))
            if self._landing is not None and self._soles_down[self._landing[0]]:
                self._record_landing(*self._landing)
            self._ticks += 1
            if self._ticks % self._frame_every == 0:
                self.log.frame_t.append(t)
                self.log.frame_q.append(self.jmap.q_from_mujoco(d.qpos))
        self._record_sample()
        return None

    def frames(self) -> tuple[np.ndarray, list[np.ndarray]]:
        """Times [s] and Pinocchio configurations of the measured body at its frame rate."""
        return np.asarray(self.log.frame_t), self.log.frame_q

    def _real_sole(self, side: int) -> tuple[np.ndarray, np.ndarray] | None:
        """MuJoCo's pose of the sole of ``side``, ``(centre (2,) [m], world_from_sole
        (2, 2))``, when it is measured down after the last tick; else None. Views of the
        MuJoCo data, valid until the next physics step."""
        if side == BOTH or not self._soles_down[side]:
            return None
        b = self.sole_bodies[side]
        return self.d.xpos[b][:2], self.d.xmat[b].reshape(3, 3)[:2, :2]

    def _pedestrian_contacts(self, t: float) -> None:
        if self.log.contact_time is not None:
            return
        hits = robot_contacts(self.m, self.d, self.mj.robot_geoms, self.mj.pedestrian_geoms)
        if hits:
            self.log.contact_time = t
            names = sorted({self.mj.body_of_geom_name[g] for g, _ in hits})
            self.log.contact_bodies = names
            self.log.contact_standing = all(self._soles_down)
            self.log.contact_plan_at_rest = self._plan_at_rest

    def _end(self, verdict: str, message: str, t: float) -> str:
        """End the walk at ``t`` [s]: "fell" or "diverged", and why."""
        self.ended, self.message = verdict, message
        self.log.fall_time = t
        return verdict

    def _check(self, t: float, c_ref: np.ndarray) -> str | None:
        """Fall and divergence checks, then the margins, after one tick of physics."""
        s, d, log = self.settings, self.d, self.log
        # MuJoCo resets a state that became NaN (with a warning): count those too.
        bad = d.warning.number[self._bad_warnings].any()
        # ``not <=`` is true for NaN too; a finite sum of qpos means finite entries.
        if bad or not np.abs(d.qvel).max() <= s.max_qvel or not math.isfinite(d.qpos.sum()):
            return self._end("diverged", f"MuJoCo state not finite or exploding at t = {t:.3f} s",
                             t)
        com, vel = self._measured = self.com_state()
        if self.balance is not None:
            self.balance.measure(d)
        log.com_error.append(math.hypot(com[0] - c_ref[0], com[1] - c_ref[1]))
        base_z = d.qpos[2]
        tilt = math.acos(min(1.0, max(-1.0, d.xmat[self.root][8])))
        soles, foreign, zmp = self.ground.read(d)
        self._soles_down = soles
        self._zmp_now = zmp
        for k in (0, 1):
            self._flew[k] = self._flew[k] or not soles[k]
        reason = None
        if base_z < s.fall_height_m:
            reason = f"base height {base_z:.2f} m below {s.fall_height_m} m"
        elif tilt > s.max_tilt_rad:
            reason = (f"base tilt {math.degrees(tilt):.0f} deg above "
                      f"{math.degrees(s.max_tilt_rad):.0f} deg")
        elif foreign:
            reason = "a robot geom other than the soles touched the floor"
        if reason is not None:
            log.fall_reason = reason
            return self._end("fell", reason, t)
        touching = []
        for k in (0, 1):
            b = self.sole_bodies[k]
            if soles[k]:
                touching.append(b)
                log.stance_tilt = max(log.stance_tilt, math.acos(min(1.0, d.xmat[b][8])))
                start = self._contact_start[k]
                if start is None:
                    start = self._contact_start[k] = d.xpos[b][:2].copy()
                log.slip = max(log.slip, math.hypot(d.xpos[b][0] - start[0],
                                                    d.xpos[b][1] - start[1]))
            else:
                self._contact_start[k] = None
        if zmp is not None and touching:
            size = self.mj.desc.sole_size_m
            if len(touching) == 1:
                b = touching[0]
                margin = rectangle_margin(zmp, d.xpos[b], d.xmat[b], size)
            else:
                corners = [sole_corners(d.xpos[b], d.xmat[b].reshape(3, 3), size)
                           for b in touching]
                margin = polygon_margin(zmp, convex_hull(np.vstack(corners)))
            log.zmp_margin.append(margin)
            log.last_zmp = zmp
        if self.crowd.size:
            people = self.crowd.at(t)
            dist = np.hypot(people[:, 0] - com[0], people[:, 1] - com[1])
            nearest = self._nearest_person_m = float(dist.min())
            log.min_distance = min(log.min_distance, nearest)
            if log.within_sigma0 is None and nearest < self.sigma0_m:
                speed = math.hypot(vel[0], vel[1])
                log.within_sigma0 = (t, not (self._plan_at_rest and speed < 0.1), speed)
        return None

    def _record_landing(self, side: int, planned_m: tuple[float, float]) -> None:
        """The sole of ``side``, down at the start of its stance, against the plan's footstep
        ``planned_m`` [m]: position error [m] and heading [rad] (the plan's feet point along
        x)."""
        b = self.sole_bodies[side]
        pos, rot = self.d.xpos[b], self.d.xmat[b]
        self.log.landing_error.append(math.hypot(pos[0] - planned_m[0], pos[1] - planned_m[1]))
        self.log.landing_yaw.append(abs(math.atan2(rot[3], rot[0])))
        self._flew[side] = False
        self._landing = None

    def _record_sample(self) -> None:
        com, _ = self.com_state()
        log = self.log
        log.com_measured.append(com)
        log.base_height.append(float(self.d.qpos[2]))
        log.zmp.append(log.last_zmp if log.last_zmp is not None else np.full(2, np.nan))
        log.q.append(self.d.qpos.copy())

    # -- results ----------------------------------------------------------------------------
    def verdict(self, walk_s: float) -> BodyVerdict:
        """The body's verdict; ``walk_s`` is the wall time of the walk (the episode's loop,
        without building the body), so the real-time factor is walked time over it [s / s]."""
        walked_s = self._ticks * self.tracker.dt_s
        return verdict_of(self.log, self.ended, self.message,
                          walked_s / walk_s if walk_s > 0 else None, self.wall)

    def trace(self, rows: int) -> dict[str, np.ndarray]:
        log = self.log

        def pad(values, shape):  # rows the body did not reach (it fell) stay NaN
            out = np.full((rows, *shape), np.nan)
            arr = np.asarray(values)[:rows]
            out[:len(arr)] = arr
            return out

        return {"com_measured": pad(log.com_measured, (3,)),
                "base_height": pad(log.base_height, ()),
                "zmp_measured": pad(log.zmp, (2,)),
                "q": pad(log.q, (self.m.nq,))}

