"""NEAT genomes and their operators: historical markings, alignment, crossover and mutation.

A genome is a list of connection genes sorted by innovation number, held as five parallel arrays
``innov, src, dst, weight, enabled [G]``. Node ids follow :mod:`conevo.networks.graph`: sensors
``0 .. P-1``, bias ``P``, outputs ``P+1 .. P+O``, hidden nodes above. A genome's nodes are the
ones its genes mention (enabled or not); its network (:meth:`Genome.spec`) is the enabled genes.

Historical markings (Stanley & Miikkulainen 2002, section 3.2): every structural mutation gets
global innovation numbers from an :class:`Innovations` table, and the same mutation made twice in
one generation gets the same numbers. The direct links from a sensor or the bias to an output
have fixed numbers (``src * O + output index``), so the initial genes and the links of the
add-sensor mutation are homologous across the whole run.

Every operator is a pure function: it returns a new genome and never writes into its arguments,
so genomes can share arrays (an elite copy is the same object).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numba
import numpy as np

from conevo.networks import GraphSpec


class Random(Protocol):
    """The part of :class:`numpy.random.Generator` the operators draw from."""

    def random(self, size=None): ...

    def uniform(self, low: float, high: float, size=None): ...

    def integers(self, high: int): ...


class UniformBuffer:
    """Uniform draws of a seeded generator fetched in blocks: many small draws, few calls.

    Offers ``random``, ``uniform`` and ``integers`` like :class:`numpy.random.Generator`
    (``integers(n)`` is ``floor(u * n)``). A buffer is a pure function of the generator's state
    when it was made, so a strategy that makes one per generation and drops it at the end
    continues exactly from a checkpoint of the generator.
    """

    def __init__(self, rng: np.random.Generator, block: int = 8192) -> None:
        self._rng, self._block = rng, block
        self._buf = np.zeros(0)
        self._pos = 0

    def random(self, size: int | None = None):
        n = 1 if size is None else int(size)
        if self._pos + n > self._buf.shape[0]:
            self._buf = self._rng.random(max(self._block, n))
            self._pos = 0
        out = self._buf[self._pos:self._pos + n]
        self._pos += n
        return float(out[0]) if size is None else out

    def uniform(self, low: float, high: float, size: int | None = None):
        return low + (high - low) * self.random(size)

    def integers(self, high: int) -> int:
        return min(int(self.random() * high), high - 1)


@dataclass(frozen=True, eq=False)
class Genome:
    """Connection genes sorted by innovation number (see the module docstring)."""

    num_inputs: int
    num_outputs: int
    innov: np.ndarray     # [G] int64, strictly increasing
    src: np.ndarray       # [G] int64 source node ids
    dst: np.ndarray       # [G] int64 target node ids (outputs or hidden)
    weight: np.ndarray    # [G] float64
    enabled: np.ndarray   # [G] bool

    @property
    def size(self) -> int:
        return int(self.innov.shape[0])

    @property
    def first_hidden(self) -> int:
        return self.num_inputs + 1 + self.num_outputs

    def nodes(self) -> np.ndarray:
        """Ids of every node the genome mentions, plus the bias and the outputs."""
        fixed = np.arange(self.num_inputs, self.first_hidden)
        return np.union1d(fixed, np.concatenate([self.src, self.dst]))

    def sensors(self) -> np.ndarray:
        """Sensor ids (inputs ``0 .. P-1``) the genome uses."""
        return np.unique(self.src[self.src < self.num_inputs])

    def spec(self) -> GraphSpec:
        """The network: every enabled gene as a link."""
        on = self.enabled
        links = tuple(zip(self.src[on].tolist(), self.dst[on].tolist(), self.weight[on].tolist(),
                          strict=True))
        return GraphSpec(self.num_inputs, self.num_outputs, links)


def make_genome(num_inputs: int, num_outputs: int, innov, src, dst, weight, enabled) -> Genome:
    """A genome from gene lists in any order (sorted here by innovation number)."""
    innov = np.asarray(innov, np.int64)
    order = np.argsort(innov, kind="stable")
    return Genome(num_inputs, num_outputs, innov[order], np.asarray(src, np.int64)[order],
                  np.asarray(dst, np.int64)[order], np.asarray(weight, np.float64)[order],
                  np.asarray(enabled, np.bool_)[order])


class Innovations:
    """The global innovation and node counters, and this generation's structural mutations.

    ``link(src, dst)`` and ``split(innov)`` return the same numbers for the same mutation until
    :meth:`new_generation`. Sensor/bias-to-output links use their fixed numbers.
    """

    def __init__(self, num_inputs: int, num_outputs: int, next_innov: int | None = None,
                 next_node: int | None = None) -> None:
        self.num_inputs, self.num_outputs = num_inputs, num_outputs
        self.next_innov = (num_inputs + 1) * num_outputs if next_innov is None else next_innov
        self.next_node = num_inputs + 1 + num_outputs if next_node is None else next_node
        self._links: dict[tuple[int, int], int] = {}
        self._splits: dict[int, tuple[int, int, int]] = {}

    def direct(self, src: int, dst: int) -> int:
        """Fixed number of the link from sensor or bias ``src`` to output ``dst``."""
        return src * self.num_outputs + (dst - self.num_inputs - 1)

    def link(self, src: int, dst: int) -> int:
        """Innovation number of a new link ``src -> dst``."""
        if src <= self.num_inputs and dst <= self.num_inputs + self.num_outputs:
            return self.direct(src, dst)
        key = (src, dst)
        if key not in self._links:
            self._links[key] = self.next_innov
            self.next_innov += 1
        return self._links[key]

    def split(self, innov: int) -> tuple[int, int, int]:
        """``(new node id, innovation in, innovation out)`` for splitting gene ``innov``."""
        if innov not in self._splits:
            self._splits[innov] = (self.next_node, self.next_innov, self.next_innov + 1)
            self.next_node += 1
            self.next_innov += 2
        return self._splits[innov]

    def new_generation(self) -> None:
        """Forget this generation's mutations: later repeats get new numbers."""
        self._links.clear()
        self._splits.clear()


def initial_genome(num_inputs: int, num_outputs: int, sensors: np.ndarray,
                   weight_range: float, rng: np.random.Generator) -> Genome:
    """``sensors`` and the bias fully connected to every output, weights U(-r, r)."""
    sources = np.concatenate([np.sort(np.asarray(sensors, np.int64)), [num_inputs]])
    outputs = np.arange(num_inputs + 1, num_inputs + 1 + num_outputs)
    src = np.repeat(sources, num_outputs)
    dst = np.tile(outputs, sources.shape[0])
    innov = src * num_outputs + (dst - num_inputs - 1)
    weight = rng.uniform(-weight_range, weight_range, src.shape[0])
    return make_genome(num_inputs, num_outputs, innov, src, dst, weight,
                       np.ones(src.shape[0], np.bool_))


# --- alignment and compatibility -------------------------------------------------------------

@numba.njit(cache=True)
def align(a_innov, b_innov):
    """Merge two innovation lists: ``(ia, ib)`` per distinct innovation, -1 where absent."""
    n = a_innov.shape[0] + b_innov.shape[0]
    ia = np.empty(n, np.int64)
    ib = np.empty(n, np.int64)
    i = j = k = 0
    while i < a_innov.shape[0] or j < b_innov.shape[0]:
        if j == b_innov.shape[0] or (i < a_innov.shape[0] and a_innov[i] < b_innov[j]):
            ia[k], ib[k] = i, -1
            i += 1
        elif i == a_innov.shape[0] or b_innov[j] < a_innov[i]:
            ia[k], ib[k] = -1, j
            j += 1
        else:
            ia[k], ib[k] = i, j
            i += 1
            j += 1
        k += 1
    return ia[:k], ib[:k]


@numba.njit(cache=True)
def _distance(a_innov, a_w, b_innov, b_w, c_excess, c_disjoint, c_weight):
    """δ of two gene lists, walking them together (no allocation: speciation's hot loop)."""
    na, nb = a_innov.shape[0], b_innov.shape[0]
    i = j = excess = disjoint = matching = 0
    wdiff = 0.0
    while i < na and j < nb:
        if a_innov[i] == b_innov[j]:
            matching += 1
            wdiff += abs(a_w[i] - b_w[j])
            i += 1
            j += 1
        elif a_innov[i] < b_innov[j]:
            disjoint += 1
            i += 1
        else:
            disjoint += 1
            j += 1
    excess = (na - i) + (nb - j)  # genes beyond the other genome's last innovation
    mean_w = wdiff / matching if matching else 0.0
    return c_excess * excess + c_disjoint * disjoint + c_weight * mean_w


def compatibility(a: Genome, b: Genome, c_excess: float, c_disjoint: float,
                  c_weight: float) -> float:
    """δ = c1·E + c2·D + c3·W̄ (N = 1; W̄ over matching genes, disabled ones included)."""
    return float(_distance(a.innov, a.weight, b.innov, b.weight, c_excess, c_disjoint, c_weight))


@numba.njit(cache=True)
def assign_species(innov, weight, start, reps, c_excess, c_disjoint, c_weight, threshold):
    """Speciate packed genomes in order against representatives (rows of the same pack).

    Genome rows ``start[g] .. start[g+1]`` of ``innov``/``weight``; ``reps`` are the rows of the
    existing species' representatives (all before the genomes to assign, which are the rows
    ``len(reps) ..``). Each genome joins the first species with δ < threshold, or founds a new
    one and becomes its representative. Returns the species index of every assigned genome.
    """
    n_reps = reps.shape[0]
    n = start.shape[0] - 1 - n_reps
    rep_rows = np.empty(n_reps + n, np.int64)
    rep_rows[:n_reps] = reps
    count = n_reps
    out = np.empty(n, np.int64)
    for g in range(n):
        row = n_reps + g
        ai, aw = innov[start[row]:start[row + 1]], weight[start[row]:start[row + 1]]
        out[g] = -1
        for s in range(count):
            r = rep_rows[s]
            d = _distance(ai, aw, innov[start[r]:start[r + 1]], weight[start[r]:start[r + 1]],
                          c_excess, c_disjoint, c_weight)
            if d < threshold:
                out[g] = s
                break
        if out[g] < 0:
            rep_rows[count] = row
            out[g] = count
            count += 1
    return out


# --- crossover and weight mutation ----------------------------------------------------------
#
# Both are compiled kernels that write into preallocated arrays, so that ``breed`` can make a
# whole generation in one call; ``crossover`` and ``mutate_weights`` run them on one genome.

@numba.njit(cache=True)
def _cross_into(a_innov, a_src, a_dst, a_w, a_on, b_innov, b_src, b_dst, b_w, b_on,
                better, average, keep_disabled, picked_enabled, u, innov, src, dst, w, on, k):
    """Write the child of a and b at ``k ..`` of the output arrays; returns the end.

    ``better``: 1 if a is fitter, -1 if b is, 0 on a tie. ``u``: 2 uniforms per aligned gene.
    """
    first = k
    ia, ib = align(a_innov, b_innov)
    for m in range(ia.shape[0]):
        i, j = ia[m], ib[m]
        if i >= 0 and j >= 0:
            take_a = u[2 * m] < 0.5
            g_innov = a_innov[i]
            g_src, g_dst = (a_src[i], a_dst[i]) if take_a else (b_src[j], b_dst[j])
            if average:
                g_w = 0.5 * (a_w[i] + b_w[j])
            else:
                g_w = a_w[i] if take_a else b_w[j]
            g_on = not ((not a_on[i] or not b_on[j]) and u[2 * m + 1] < keep_disabled)
            if picked_enabled and not average:
                g_on = g_on and (a_on[i] if take_a else b_on[j])
        elif i >= 0:
            if not (better > 0 or (better == 0 and u[2 * m] < 0.5)):
                continue
            g_innov, g_src, g_dst, g_w, g_on = a_innov[i], a_src[i], a_dst[i], a_w[i], a_on[i]
        else:
            if not (better < 0 or (better == 0 and u[2 * m] < 0.5)):
                continue
            g_innov, g_src, g_dst, g_w, g_on = b_innov[j], b_src[j], b_dst[j], b_w[j], b_on[j]
        duplicate = False
        for q in range(first, k):  # one link under two innovation numbers: keep the older
            if src[q] == g_src and dst[q] == g_dst:
                duplicate = True
                break
        if not duplicate:
            innov[k], src[k], dst[k], w[k], on[k] = g_innov, g_src, g_dst, g_w, g_on
            k += 1
    return k


#: Weight-mutation schemes: ``"gene"`` treats every gene alike; ``"cpp"`` is NEAT C++'s
#: ``Genome::mutate_link_weights`` (see :func:`_perturb`).
WEIGHT_SCHEMES = ("gene", "cpp")


@numba.njit(cache=True)
def _perturb(w, hit, replace, noise, gene_prob, replace_prob, cauchy_noise, power, cap, clip,
             cpp, severe):
    """In place: the weight mutations of one genome, then each weight clipped to ±clip.

    ``cpp`` False: each weight with ``hit < gene_prob`` gets a noise draw added (or, with
    ``replace < replace_prob``, is set to it). ``cpp`` True (NEAT C++, ``gene_prob`` its
    ``rate``): a weight is perturbed when ``hit > g`` and replaced when ``c < hit <= g``, with
    ``(g, c)`` = (0.3, 0.1) in a ``severe`` genome, (0.5, 0.3) for the genes after the first
    80 % of a genome of at least 10, else (1 − rate, 1 − rate − 0.1) when ``replace > 0.5``
    and (1 − rate, 1 − rate) otherwise.

    Noise from the uniforms ``noise``: U(-power, power), or Cauchy(0, power) truncated to
    ±cap by its inverse CDF (the same distribution as resampling draws beyond the cap).
    """
    lo, hi = 0.0, 1.0
    if cauchy_noise:
        lo = 0.5 + math.atan(-cap / power) / math.pi
        hi = 0.5 + math.atan(cap / power) / math.pi
    n = w.shape[0]
    for i in range(n):
        if cpp:
            if severe:
                perturb_above, replace_above = 0.3, 0.1
            elif n >= 10 and i > 0.8 * n:
                perturb_above, replace_above = 0.5, 0.3
            elif replace[i] > 0.5:
                perturb_above, replace_above = 1.0 - gene_prob, 0.9 - gene_prob
            else:
                perturb_above, replace_above = 1.0 - gene_prob, 1.0 - gene_prob
            if hit[i] <= replace_above:
                continue
            add = hit[i] > perturb_above
        elif hit[i] < gene_prob:
            add = replace[i] >= replace_prob
        else:
            continue
        v = lo + (hi - lo) * noise[i]
        d = power * math.tan(math.pi * (v - 0.5)) if cauchy_noise else power * (2 * v - 1)
        w[i] = w[i] + d if add else d
        w[i] = min(max(w[i], -clip), clip)


@numba.njit(cache=True)
def breed(innov, src, dst, weight, enabled, start, mom, dad, better, average, perturb,
          severe, keep_disabled, picked_enabled, gene_prob, replace_prob, cauchy_noise, power,
          cap, clip, cpp, u):
    """A generation's children from packed parents (rows ``start[g] .. start[g+1]``).

    Child c is the crossover of ``mom[c]`` and ``dad[c]``, or a copy of ``mom[c]`` when
    ``dad[c] < 0``; its weights are then mutated (:func:`_perturb`, the C++ scheme where
    ``cpp``, with ``severe[c]``) where ``perturb[c]``. With ``n_c`` the genes of its parents
    together, it reads the next ``5 * n_c`` uniforms of ``u``: 2 per gene for crossover, then
    hit, replace and noise. Returns the packed children ``(innov, src, dst, weight, enabled,
    start)``.

    Crossover aligns the parents by innovation number (2002, section 3.2). Matching genes: the
    weight of a random parent (``average[c]`` False, "multipoint") or the mean of both
    ("multipoint average"); a gene disabled in either parent is disabled with probability
    ``keep_disabled`` (else enabled), and with ``picked_enabled`` a random pick also keeps a
    disabled gene it picked disabled (NEAT C++ ``mate_multipoint``, which copies the picked
    gene). Disjoint and excess genes come from the fitter parent (``better[c]``: 1 mom, -1
    dad), or each from its parent with probability 1/2 on a tie (JAIR 2004, Fig. 4). A link
    present under two innovation numbers is kept once (the older).

    Weight mutation (``gene_prob``, ``replace_prob``): each gene with probability
    ``gene_prob`` gets noise added, or (``replace_prob``) is set to a fresh noise draw; the C++
    scheme is ``mutate_link_weights`` with rate ``gene_prob``: a ``severe`` genome's genes are
    perturbed 70 %, replaced 20 %, kept 10 %; in the others the last 20 % of a genome of at
    least 10 genes is perturbed 50 %, replaced 20 %, kept 30 %, and the rest perturbed with
    probability ``rate``. Noise is U(-power, power), or Cauchy(0, power) limited to ±``cap``
    (``cauchy_noise``); every weight is then clipped to ±``clip``.
    """
    n = mom.shape[0]
    bound = np.empty(n, np.int64)
    for c in range(n):
        bound[c] = start[mom[c] + 1] - start[mom[c]]
        if dad[c] >= 0:
            bound[c] += start[dad[c] + 1] - start[dad[c]]
    total = bound.sum()
    o_innov, o_src, o_dst = (np.empty(total, np.int64), np.empty(total, np.int64),
                             np.empty(total, np.int64))
    o_w, o_on = np.empty(total), np.empty(total, np.bool_)
    o_start = np.zeros(n + 1, np.int64)
    k = 0
    r = 0
    for c in range(n):
        a0, a1 = start[mom[c]], start[mom[c] + 1]
        b = bound[c]
        if dad[c] >= 0:
            d0, d1 = start[dad[c]], start[dad[c] + 1]
            end = _cross_into(innov[a0:a1], src[a0:a1], dst[a0:a1], weight[a0:a1],
                              enabled[a0:a1], innov[d0:d1], src[d0:d1], dst[d0:d1],
                              weight[d0:d1], enabled[d0:d1], better[c], average[c],
                              keep_disabled, picked_enabled, u[r:r + 2 * b], o_innov, o_src,
                              o_dst, o_w, o_on, k)
        else:
            end = k + (a1 - a0)
            o_innov[k:end], o_src[k:end], o_dst[k:end] = innov[a0:a1], src[a0:a1], dst[a0:a1]
            o_w[k:end], o_on[k:end] = weight[a0:a1], enabled[a0:a1]
        r += 2 * b
        if perturb[c]:
            g = end - k
            _perturb(o_w[k:end], u[r:r + g], u[r + b:r + b + g], u[r + 2 * b:r + 2 * b + g],
                     gene_prob, replace_prob, cauchy_noise, power, cap, clip, cpp, severe[c])
        r += 3 * b
        k = end
        o_start[c + 1] = k
    return o_innov[:k], o_src[:k], o_dst[:k], o_w[:k], o_on[:k], o_start


# --- structural mutations --------------------------------------------------------------------

def _with_genes(g: Genome, innov, src, dst, weight, enabled=None) -> Genome:
    """``g`` plus new enabled genes (or replacing ``g.enabled`` first), kept sorted."""
    on = g.enabled if enabled is None else enabled
    return make_genome(g.num_inputs, g.num_outputs, np.concatenate([g.innov, innov]),
                       np.concatenate([g.src, src]), np.concatenate([g.dst, dst]),
                       np.concatenate([g.weight, weight]),
                       np.concatenate([on, np.ones(len(innov), np.bool_)]))


#: NEAT C++ treats genomes below this many genes as "small" when choosing a link to split.
SMALL_GENOME = 15


def split_candidate(g: Genome, choice: str, rng: Random) -> int | None:
    """Index of the gene that add-node splits, or None when there is none.

    ``"uniform"``: any enabled link, uniformly. ``"oldest"`` (NEAT C++ ``mutate_add_node``):
    links from the bias are never split; in a genome of fewer than ``SMALL_GENOME`` genes the
    walk starts at the oldest enabled gene and moves to the next one with probability 0.3 (the
    split fails if it stops on a disabled gene), which spreads new nodes over the old links
    instead of chaining them on the newest; larger genomes pick uniformly.
    """
    if choice == "uniform":
        candidates = np.flatnonzero(g.enabled)
    else:
        genes = np.flatnonzero(g.src != g.num_inputs)
        if g.size < SMALL_GENOME:
            on = np.flatnonzero(g.enabled[genes])
            if on.size == 0:
                return None
            k = int(on[0])
            while k < genes.size and rng.random() < 0.3:
                k += 1
            return int(genes[k]) if k < genes.size and g.enabled[genes[k]] else None
        candidates = genes[g.enabled[genes]]
    if candidates.size == 0:
        return None
    return int(candidates[rng.integers(candidates.size)])


def add_node(g: Genome, choice: str, innovations: Innovations, rng: Random) -> Genome:
    """Split a link a→b (see :func:`split_candidate`): disable it, add a→c with weight 1 and
    c→b with the old weight, under the innovation numbers of this generation's split."""
    k = split_candidate(g, choice, rng)
    if k is None:
        return g
    node, innov_in, innov_out = innovations.split(int(g.innov[k]))
    enabled = g.enabled.copy()
    enabled[k] = False
    return _with_genes(g, [innov_in, innov_out], [g.src[k], node], [node, g.dst[k]],
                       [1.0, g.weight[k]], enabled)


@numba.njit(cache=True)
def _open_links(nodes, first_target, src, dst, on):
    """Every absent link between the sorted ``nodes`` (targets from ``first_target`` up) and
    whether it is recurrent: a self-loop, or its target already reaches its source over enabled
    links.
    """
    n = nodes.shape[0]
    si = np.searchsorted(nodes, src)
    di = np.searchsorted(nodes, dst)
    adj = np.zeros((n, n), np.bool_)
    exists = np.zeros((n, n), np.bool_)
    for e in range(src.shape[0]):
        s, d = si[e], di[e]
        exists[s, d] = True
        if on[e]:
            adj[s, d] = True
    reach = np.zeros((n, n), np.bool_)  # reach[x, y]: a path x -> ... -> y exists
    stack = np.empty(n, np.int64)
    for x in range(n):
        top = 0
        for y in range(n):
            if adj[x, y] and not reach[x, y]:
                reach[x, y] = True
                stack[top] = y
                top += 1
        while top > 0:
            top -= 1
            z = stack[top]
            for y in range(n):
                if adj[z, y] and not reach[x, y]:
                    reach[x, y] = True
                    stack[top] = y
                    top += 1
    out_src = np.empty(n * n, np.int64)
    out_dst = np.empty(n * n, np.int64)
    out_rec = np.empty(n * n, np.bool_)
    c = 0
    for s in range(n):
        for d in range(n):
            if nodes[d] >= first_target and not exists[s, d]:
                out_src[c], out_dst[c] = nodes[s], nodes[d]
                out_rec[c] = s == d or reach[d, s]
                c += 1
    return out_src[:c], out_dst[:c], out_rec[:c]


def open_links(g: Genome) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(src, dst, recurrent)`` of every link the genome could add (see :func:`add_link`)."""
    return _open_links(g.nodes(), g.num_inputs + 1, g.src, g.dst, g.enabled)


def add_link(g: Genome, recurrent_prob: float, weight_range: float,
             innovations: Innovations, rng: Random) -> Genome:
    """Connect two unconnected nodes of the genome with a U(-r, r) weight.

    With probability ``recurrent_prob`` the new link is a recurrent one (it closes a cycle or
    is a self-loop), otherwise a feed-forward one, as NEAT's ``recur_only_prob``; nothing is
    added when no such link is open.
    """
    src, dst, rec = open_links(g)
    want = rng.random() < recurrent_prob
    pick = np.flatnonzero(rec == want)
    if pick.size == 0:
        return g
    k = int(pick[rng.integers(pick.size)])
    s, d = int(src[k]), int(dst[k])
    w = rng.uniform(-weight_range, weight_range)
    return _with_genes(g, [innovations.link(s, d)], [s], [d], [w])


def add_sensor(g: Genome, weight_range: float, innovations: Innovations,
               rng: Random) -> Genome:
    """Connect a random unused sensor to every output with U(-r, r) weights (FS-NEAT style)."""
    unused = np.setdiff1d(np.arange(g.num_inputs), g.sensors())
    if unused.size == 0:
        return g
    s = int(unused[rng.integers(unused.size)])
    outputs = np.arange(g.num_inputs + 1, g.first_hidden)
    innov = [innovations.direct(s, int(o)) for o in outputs]
    w = rng.uniform(-weight_range, weight_range, outputs.shape[0])
    return _with_genes(g, innov, np.full(outputs.shape[0], s), outputs, w)


def toggle_enable(g: Genome, rng: Random) -> Genome:
    """Flip the flag of one random gene (NEAT C++ ``mutate_toggle_enable``): a disabled gene
    is enabled; an enabled one is disabled only if another enabled gene leaves its source
    node, so that no part of the network is cut off from its inputs."""
    k = rng.integers(g.size)
    if g.enabled[k]:
        others = (g.src == g.src[k]) & g.enabled
        others[k] = False
        if not others.any():
            return g
    enabled = g.enabled.copy()
    enabled[k] = not enabled[k]
    return Genome(g.num_inputs, g.num_outputs, g.innov, g.src, g.dst, g.weight, enabled)


def reenable(g: Genome) -> Genome:
    """Enable the oldest disabled gene, if any (NEAT C++ ``mutate_gene_reenable``)."""
    off = np.flatnonzero(~g.enabled)
    if off.size == 0:
        return g
    enabled = g.enabled.copy()
    enabled[off[0]] = True
    return Genome(g.num_inputs, g.num_outputs, g.innov, g.src, g.dst, g.weight, enabled)


# --- packing ---------------------------------------------------------------------------------

GENE_FIELDS = {"innov": np.int64, "src": np.int64, "dst": np.int64, "weight": np.float64,
               "enabled": np.bool_}


def pack(genomes: list[Genome], names=tuple(GENE_FIELDS)) -> dict[str, np.ndarray]:
    """Genomes as flat arrays: genes of genome i are rows ``start[i] .. start[i+1]`` of each
    gene field in ``names``."""
    start = np.zeros(len(genomes) + 1, np.int64)
    np.cumsum([g.innov.shape[0] for g in genomes], out=start[1:])
    out = {"start": start}
    for name in names:
        parts = [getattr(g, name) for g in genomes]
        out[name] = np.concatenate(parts) if parts else np.zeros(0, GENE_FIELDS[name])
    return out


def unpack(arrays: dict[str, np.ndarray], num_inputs: int, num_outputs: int) -> list[Genome]:
    """Inverse of :func:`pack`."""
    start = np.asarray(arrays["start"], np.int64)
    fields = [np.asarray(arrays[k], t) for k, t in GENE_FIELDS.items()]
    return [Genome(num_inputs, num_outputs, *(f[start[i]:start[i + 1]].copy() for f in fields))
            for i in range(start.shape[0] - 1)]
