"""The sensorimotor map: spatial memory, action memory, action layer, planning, obstacle and appearance hooks."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from nao_bt.model import obstacle as obs
from nao_bt.model import reward
from nao_bt.model.action_memory import ActionMemory
from nao_bt.model.appearance import AppearanceMemory
from nao_bt.model.descriptors import FeatureSet
from nao_bt.model.matching import match_scores, place_match_scores, pooled_match_scores
from nao_bt.model.config import MapConfig
from nao_bt.model.dnf import DNF
from nao_bt.model.graph import Graph
from nao_bt.model.gwr import GWR, GWRStep, weighted_activity


@dataclass(frozen=True)
class PersonTarget:
    """Approach a person: weighted hypotheses of where they are (Eq. 27).

    Attributes:
        positions: hypothesis positions, shape (n, 2), [px].
        weights: their probabilities, shape (n,).
    """

    positions: np.ndarray
    weights: np.ndarray


@dataclass(frozen=True)
class ObjectTarget:
    """Find an object: the features of a query image, matched against the appearance memory (Eq. 28).

    Attributes:
        features: the query's keypoints and descriptors.
    """

    features: FeatureSet


Target = PersonTarget | ObjectTarget | np.ndarray


@dataclass(frozen=True)
class PlanResult:
    """One planning tick (Eqs. 1, 14, 21-34).

    Attributes:
        s_r: robot activity s^r (Eq. 1 over the robot's hypotheses), shape (m,).
        goodness: goodness of match m with the target (Eq. 27 or 28), shape (m,).
        r0: initial reward (Eqs. 29-30), shape (m,).
        r: spread reward (Eqs. 31-33), shape (m,).
        q_d: desired next state (Eq. 34), shape (m,), in [0, 1].
        action_input: I of Eq. 14, shape (36,).
        u: DNF potentials after one step (Eq. 21), shape (36,).
        o_d: desired orientation (Eqs. 24-25), image angle [rad]; nan when the field has no bump.
        turn: heading command of Eq. 26 (normalized moveToward theta), [1]; 0 without an orientation.
        at_target: True when the robot's most active neuron is one of the target's seeds (r0 > 0).
    """

    s_r: np.ndarray
    goodness: np.ndarray
    r0: np.ndarray
    r: np.ndarray
    q_d: np.ndarray
    action_input: np.ndarray
    u: np.ndarray
    o_d: float
    turn: float
    at_target: bool


def _hyps(hyps: Any, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n, 2) and weights (n,) from (positions, weights) or an object with those attributes."""
    if weights is None:
        if hasattr(hyps, "positions") and hasattr(hyps, "weights"):
            return np.asarray(hyps.positions, dtype=float).reshape(-1, 2), np.asarray(hyps.weights, dtype=float)
        pos, w = hyps
        return np.asarray(pos, dtype=float).reshape(-1, 2), np.asarray(w, dtype=float)
    return np.asarray(hyps, dtype=float).reshape(-1, 2), np.asarray(weights, dtype=float)


class SensorimotorMap:
    """The paper's sensorimotor map (Sections 4-5) built from its parts.

    Learning: observe_person() (GWR, Eqs. 1-12, plus action learning, Eqs. 15-20: on every observed
    transition between connected winners, or on all the winner's connections at every sample with
    ActionConfig.learn_all_winner_edges), observe_robot() (the same from the robot's own tracked
    positions, beyond the paper) and observe_appearance() (Eq. 13). Navigation: plan()
    (Eqs. 1, 27-34, 14, 21-26). Obstacles (driven by nao_bt.model.reflex.Reflex, Eqs. 35-36):
    blocked_connection() (Eq. 37), adapt_to_obstacle() (Eqs. 38-39) and lower_walked() (one step of
    Eq. 38 with G = 0). These are the only code paths that compute those equations for the robot.

    Attributes:
        config: every parameter.
        graph: neurons, edges, connection weights and action weights.
        gwr: the spatial-memory learner.
        actions: the action memory.
        dnf: the action layer.
        appearance: the appearance memory (per-neuron buffers of feature sets).
        prev_winner: the winner of the previous person sample (-1 = none), for action learning.
        prev_robot_winner: the winner of the previous robot sample (-1 = none), for action learning.
    """

    def __init__(self, config: MapConfig | None = None, graph: Graph | None = None,
                 appearance: AppearanceMemory | None = None) -> None:
        """Create an empty map (or wrap a loaded graph and appearance memory).

        Args:
            config: parameters (MapConfig's defaults, the tuned preset).
            graph: an existing graph (load_map), or None.
            appearance: an existing AppearanceMemory (load_map), or None for a new one.
        """
        self.config = config if config is not None else MapConfig()
        cfg = self.config
        self.gwr = GWR(cfg.gwr, graph, n_actions=cfg.action.n_directions)
        self.graph = self.gwr.graph
        self.actions = ActionMemory(self.graph, cfg.action)
        self.dnf = DNF(cfg.dnf)
        self.appearance = appearance if appearance is not None else AppearanceMemory(config=cfg.appearance)
        self.prev_winner = -1
        self.prev_robot_winner = -1
        self._spread_memo: tuple[tuple[Any, ...], np.ndarray] | None = None  # _spread's last inputs and result

    def __repr__(self) -> str:
        return (f"SensorimotorMap(neurons={self.graph.n_neurons}, edges={self.graph.n_edges}, "
                f"samples={self.gwr.n_samples}, transitions={self.actions.n_learned}, "
                f"appearance_sets={self.appearance.n_sets})")

    @property
    def n_neurons(self) -> int:
        """Neurons in the spatial memory."""
        return self.graph.n_neurons

    @property
    def n_edges(self) -> int:
        """Connections in the spatial memory."""
        return self.graph.n_edges

    # ------------------------------------------------------------ learning
    def _follow(self, o2n: np.ndarray | None) -> None:
        """Remap what refers to neuron indices after neurons were removed."""
        if o2n is None:
            return
        if self.prev_winner >= 0:
            self.prev_winner = int(o2n[self.prev_winner]) if self.prev_winner < o2n.shape[0] else -1
        if self.prev_robot_winner >= 0:
            self.prev_robot_winner = int(o2n[self.prev_robot_winner]) if self.prev_robot_winner < o2n.shape[0] else -1
        self.appearance.reindex(o2n, self.graph.n_neurons)

    def _observe(self, xi: np.ndarray, prev: int) -> GWRStep:
        """GWR update with xi, then action learning (ActionMemory.learn_sample) from ``prev`` (-1: none) to the winner.

        ``prev`` is remapped if the step removed neurons (it is one of the winners remapped by _follow).
        """
        step = self.gwr.update(xi)
        o2n = step.old_to_new
        self._follow(o2n)
        if o2n is not None and prev >= 0:
            prev = int(o2n[prev]) if prev < o2n.shape[0] else -1
        self.actions.learn_sample(prev, step.winner)
        return step

    def observe_person(self, xi: np.ndarray) -> GWRStep:
        """Learn one observed position of the person: GWR update, then action learning (ActionMemory.learn_sample).

        Args:
            xi: position, shape (2,), [px].

        Returns:
            What the GWR step did.
        """
        step = self._observe(xi, self.prev_winner)
        self.prev_winner = step.winner
        return step

    def forget_person(self) -> None:
        """Forget the previous winner (the person was lost): the next sample starts a new track."""
        self.prev_winner = -1

    def observe_robot(self, xi: np.ndarray) -> GWRStep:
        """Learn one tracked position of the robot itself: the same GWR update and action learning as for the person.

        The robot's track is kept apart from the person's (its own previous winner), so no transition
        is learned between a person sample and a robot sample. The transitions between the robot's
        winners are its motion as the ceiling camera sees it (Eqs. 15-20 code the connection's
        orientation, whichever way the robot faced).

        Args:
            xi: the robot's position, shape (2,), [px].

        Returns:
            What the GWR step did.
        """
        step = self._observe(xi, self.prev_robot_winner)
        self.prev_robot_winner = step.winner
        return step

    def walked_connections(self) -> np.ndarray:
        """Which connections carry learned action weights (a transition along them was observed), shape (E,), bool."""
        g = self.graph
        e = g.n_edges
        return (g.w_fwd[:e].max(axis=1, initial=0.0) > 0.0) | (g.w_bwd[:e].max(axis=1, initial=0.0) > 0.0)

    def forget_robot(self) -> None:
        """Forget the robot's previous winner (the robot was not tracked): the next sample starts a new track."""
        self.prev_robot_winner = -1

    def learn_trajectory(self, trajectory: np.ndarray, callback: Callable[[int], None] | None = None,
                         every: int = 1000) -> int:
        """observe_person() for every row of a trajectory, fast.

        Args:
            trajectory: positions, shape (n, 2), [px]; finite.
            callback: called with the number of samples done since its last call (tqdm's update).
            every: samples between callback calls.

        Returns:
            The number of neurons at the end.
        """
        traj = np.asarray(trajectory, dtype=float)
        if traj.ndim != 2 or traj.shape[1] != 2:
            raise ValueError(f"learn_trajectory: expected positions of shape (n, 2), got {traj.shape}")
        if not np.isfinite(traj).all():
            raise ValueError("learn_trajectory: the trajectory contains NaN or infinite positions")
        step = self.gwr.update_xy
        learn = self.actions.learn_sample
        prev = self.prev_winner
        done = 0
        for k, (px, py) in enumerate(traj.tolist()):
            w, _, _, _, o2n = step(px, py)
            if o2n is not None:
                self.prev_winner = prev
                self._follow(o2n)
                prev = self.prev_winner
            learn(prev, w)
            prev = w
            if callback is not None and (k + 1) % every == 0:
                callback(k + 1 - done)
                done = k + 1
        self.prev_winner = prev
        if callback is not None and done < len(traj):
            callback(len(traj) - done)
        return self.graph.n_neurons

    def observe_appearance(self, robot: Any, features: FeatureSet, weights: np.ndarray | None = None) -> int:
        """Store the head camera's features at the robot's neuron (Eq. 13).

        Args:
            robot: the robot's hypotheses: an object with positions (n, 2) [px] and weights (n,),
                or a (positions, weights) pair, or positions with ``weights`` given.
            features: a FeatureSet.
            weights: hypothesis weights when ``robot`` is an array of positions.

        Returns:
            The neuron that received the features, or -1 (no map, no hypothesis, or the set was not
            stored: too few features or a repeated view).
        """
        if self.graph.n_neurons == 0:
            return -1
        s_r = self.robot_activity(robot, weights)
        if not s_r.size or s_r.max() <= 0.0:
            return -1
        i = int(np.argmax(s_r))
        return i if self.appearance.add(i, features) else -1

    # ------------------------------------------------------------ planning
    @property
    def _next_state_temperature(self) -> float | None:
        """Temperature of Eq. 34's softmax read-out, or None (q^d scaled by its maximum)."""
        pc = self.config.planning
        return pc.next_state_temperature if pc.softmax_next_state else None

    @property
    def planning_sigma(self) -> float:
        """Width of s^r for planning, [px]: PlanningConfig.robot_sigma, or GWRConfig.sigma when that is 0."""
        sigma = self.config.planning.robot_sigma
        return sigma if sigma > 0.0 else self.config.gwr.sigma

    def robot_activity(self, robot: Any, weights: np.ndarray | None = None, sigma: float | None = None) -> np.ndarray:
        """Robot activity s^r: Eq. 1 for each hypothesis, weighted and summed.

        Args:
            robot: hypotheses as in observe_appearance.
            weights: hypothesis weights when ``robot`` is an array of positions.
            sigma: Gaussian width, [px]; None: GWRConfig.sigma (plan() passes planning_sigma).

        Returns:
            s^r, shape (m,), in [0, sum of weights].
        """
        pos, w = _hyps(robot, weights)
        return weighted_activity(self.graph, pos, w, self.config.gwr.sigma if sigma is None else sigma)

    def object_match(self, features: FeatureSet) -> np.ndarray:
        """Eq. 28's match of every neuron's appearance with a query image's features.

        AppearanceConfig.match chooses the form: "place" (``matching.place_match_scores``: Lowe's
        ratio against the nearest descriptor stored farther than AppearanceConfig.place_radius
        away, with this map's neuron positions), "per_set" (``matching.match_scores``: the best
        stored set) or "pooled" (``matching.pooled_match_scores``: all of a neuron's features as one
        set, as printed); all with AppearanceConfig.ratio. The one code path behind
        goodness(ObjectTarget) and the SetTargetObject leaf.

        Args:
            features: the query's keypoints and descriptors.

        Returns:
            Match scores, shape (m,): matched query descriptors / query descriptors in [0, 1], or
            with AppearanceConfig.match_fraction false the number of matched query descriptors.
        """
        cfg = self.config.appearance
        n = self.graph.n_neurons
        if cfg.match == "place":
            m = place_match_scores(self.appearance, features, self.graph.positions(), cfg.place_radius, cfg.ratio)
        elif cfg.match == "per_set":
            m = match_scores(self.appearance, features, n, cfg.ratio)
        else:
            m = pooled_match_scores(self.appearance, features, n, cfg.ratio)
        return m if cfg.match_fraction else np.rint(m * len(features))

    def goodness(self, target: Target) -> np.ndarray:
        """Goodness of match m of every neuron with a target (Eq. 27 for a person, Eq. 28 for an object).

        Eq. 27 is Eq. 1 summed over the target's weighted hypotheses, computed by
        gwr.weighted_activity (equal to reward.goodness_from_hypotheses, faster on large maps);
        Eq. 28 is object_match (the form AppearanceConfig.match selects).

        Args:
            target: PersonTarget, ObjectTarget, or a precomputed m of shape (m,).

        Returns:
            m, shape (m,).
        """
        if isinstance(target, PersonTarget):
            return weighted_activity(self.graph, target.positions, target.weights, self.config.planning.sigma)
        if isinstance(target, ObjectTarget):
            return reward.goodness_from_appearance(self.object_match(target.features))
        m = np.asarray(target, dtype=float)
        if m.shape != (self.graph.n_neurons,):
            raise ValueError(f"goodness: expected m of shape ({self.graph.n_neurons},), got {m.shape}")
        return m

    def spread_reward(self, r0: np.ndarray) -> np.ndarray:
        """Reward r spread from an initial reward over the weighted connections (Eqs. 31-33).

        Args:
            r0: initial reward r(0) (Eqs. 29-30, e.g. the Target's reward), shape (m,), non-negative.

        Returns:
            r, shape (m,).
        """
        g = self.graph
        return self._spread(g.edge_ends[: g.n_edges], g.edge_c[: g.n_edges], np.asarray(r0, dtype=float))

    def _spread(self, edges: np.ndarray, c: np.ndarray, r0: np.ndarray) -> np.ndarray:
        """reward.spread_reward on the map's graph, remembered for the last inputs (read-only result).

        The spread is a pure function of the connections, their weights and r(0): while none of them
        changes (a fixed object target on an unchanged map; a planning tick repeated) the last result
        is returned instead of running Dijkstra again. Bit-identical either way.
        """
        pc = self.config.planning
        key = (self.graph.n_neurons, pc.discount, pc.combine, edges.tobytes(), c.tobytes(), r0.tobytes())
        if self._spread_memo is not None and self._spread_memo[0] == key:
            return self._spread_memo[1]
        r = reward.spread_reward(self.graph.n_neurons, edges, c, r0, pc.discount, pc.combine)
        r.flags.writeable = False
        self._spread_memo = (key, r)
        return r

    def plan(self, robot: Any, target: Target, robot_orientation: float = math.nan,
             weights: np.ndarray | None = None) -> PlanResult:
        """One planning tick: robot activity, reward spreading, q^d, Sigma-Pi input, one DNF step, heading.

        s^r is Eq. 1 over the robot's hypotheses with width ``planning_sigma``
        (PlanningConfig.robot_sigma). This is what NavigateDNF runs every tick.

        Args:
            robot: the robot's hypotheses (as in observe_appearance).
            target: what to approach (PersonTarget, ObjectTarget or a goodness vector m).
            robot_orientation: O^p, image angle, [rad]; nan gives turn = 0.
            weights: hypothesis weights when ``robot`` is an array of positions.

        Returns:
            Everything the tick computed (PlanResult).
        """
        g = self.graph
        pc = self.config.planning
        s_r = self.robot_activity(robot, weights, self.planning_sigma)
        m = self.goodness(target)
        edges = g.edge_ends[: g.n_edges]
        c = g.edge_c[: g.n_edges]
        r0 = reward.initial_reward(m, pc)
        r = self._spread(edges, c, r0)
        q_d = reward.desired_next_state(edges, c, s_r, r, pc.active_threshold, pc.exclude_alpha,
                                        self._next_state_temperature, pc.relative_alpha)
        inp = self.actions.action_input(s_r, q_d, r)
        u = self.dnf.step(inp)
        o_d = self.dnf.desired_orientation()
        turn = self.dnf.heading_command(robot_orientation)
        at = bool(s_r.size and s_r.max() > 0.0 and r0[int(np.argmax(s_r))] > 0.0)
        return PlanResult(s_r, m, r0, r, q_d, inp, u, o_d, turn, at)

    # ------------------------------------------------------------ obstacles
    def blocked_connection(self, s_r: np.ndarray, q_d: np.ndarray, heading: float = math.nan) -> int:
        """The connection along the travelling direction (Eq. 37), in the sonars' view.

        Args:
            s_r: robot activity, shape (m,).
            q_d: desired next state, shape (m,).
            heading: O^p, image angle, [rad]: only connections within ObstacleConfig.view_half_angle
                of it count; nan: any direction.

        Returns:
            The connection's edge row, or -1 (no map connection, or no travelling direction).
        """
        g = self.graph
        oc = self.config.obstacle
        return obs.blocked_connection(g.edge_ends[: g.n_edges], s_r, q_d, oc.winner_only, g.positions(), heading,
                                      oc.view_half_angle, g.edge_c[: g.n_edges] if oc.weighted_argmax else None)

    def travel_q_d(self, s_r: np.ndarray, r: np.ndarray) -> np.ndarray:
        """q^d (Eq. 34) from a given reward and the current weights, for Eq. 37 when the reflex fires.

        Args:
            s_r: robot activity now, shape (m,).
            r: the spread reward of the last planning tick (PlanResult.r), shape (m,).

        Returns:
            q^d, shape (m,), in [0, 1], read out as in plan() (PlanningConfig.softmax_next_state).
            Every neuron of alpha is rated (PlanningConfig.exclude_alpha is not applied here).
        """
        g = self.graph
        pc = self.config.planning
        return reward.desired_next_state(g.edges(), g.weights(), s_r, r, pc.active_threshold,
                                         softmax_temperature=self._next_state_temperature,
                                         relative_alpha=pc.relative_alpha)

    def adapt_to_obstacle(self, s_r: np.ndarray, G: float, edge: int, onset_weight: float,
                          dt: float | None, heading: float = math.nan) -> None:
        """One reading's weight adaptation: Eq. 38 on the held blocked connection, or Eq. 39 (recovery).

        Writes ``obstacle.adapt_activation`` into the graph's connection weights (nothing without
        connections).

        Args:
            s_r: robot activity now (GWRConfig.sigma), shape (m,).
            G: the sonar signal of Eq. 35, [1].
            edge: the connection held since the reflex fired, or -1 (nothing to lower).
            onset_weight: its weight when the reflex fired, [1].
            dt: time the reading stands for, [s]; None: one walking step.
            heading: O^p, image angle, [rad], for ObstacleConfig.recover_in_view; nan: every
                connection around the robot recovers.
        """
        g = self.graph
        n_e = g.n_edges
        if not n_e:
            return
        new_c = obs.adapt_activation(g.edge_c[:n_e], g.edge_ends[:n_e], s_r, G, edge, onset_weight,
                                     self.config.obstacle, dt, g.positions(), heading)
        g.set_weights(np.arange(n_e), new_c)

    def lower_walked(self, s_r: np.ndarray, q_d: np.ndarray, heading: float) -> int:
        """Lower the connection being walked by one walking step of Eq. 38 with G = 0.

        For a way the sonars cannot see (the ceiling camera lost the robot while walking it): the
        connection is Eq. 37's from a planning tick's s^r and q^d, in view of its heading.

        Args:
            s_r: robot activity of that planning tick (PlanResult.s_r), shape (m,).
            q_d: its desired next state (PlanResult.q_d), shape (m,).
            heading: O^p of that tick, image angle, [rad].

        Returns:
            The lowered connection's edge row, or -1 (nothing lowered: no connection, a plan for
            another number of neurons, or no travelling direction).
        """
        g = self.graph
        if np.asarray(s_r).shape[0] != g.n_neurons or g.n_edges == 0:
            return -1
        edge = self.blocked_connection(s_r, q_d, heading)
        if edge >= 0:
            c = g.edge_c[: g.n_edges]
            g.set_weights(np.arange(g.n_edges), obs.adapt_blocked(c, edge, 0.0, self.config.obstacle.tau_1))
        return edge
