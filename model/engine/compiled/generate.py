"""The kernel generated from the rule table: one numba function that delivers every message.

``model.protocol.rules.TABLE`` stays the single source. For each signal its rows, in table
order, become one chain of guard tests (``when`` on the state columns, ``conds`` through the
predicates' kernel forms) that picks the row number; for each row a straight-line body runs
the kernel forms of its actions, counts the firing, applies its updates and puts its outputs in
an outbox, sent in order after the row (a ``self`` output, always last, is fired next as a tail
call). The actions' and predicates' kernel forms are translated from their one Python source
(``translate.py``); a row with an action that cannot be translated compiles to a refusal that
names the row and the reason (``ERR_UNSUPPORTED``); the engine refuses the keywords that lead
there before a run starts.

Vocabulary of the kernel forms: ``a`` the agent, ``m`` the received message, ``sig``/``snd``
its signal and sender, ``ck``/``cn`` the cause being sent under, ``now``; ``G``/``X`` agent
columns, ``MP`` messages, ``P[OUT]`` the outgoing payload, ``o_<dest>`` the payload row for one
destination (``fresh`` starts it), ``t_<dest>`` a target an action names, ``C`` counters,
``LOG``/``LOGT`` the ledger's records; the helpers of ``helpers.py``.
"""

from __future__ import annotations

import hashlib
import re
import textwrap
from pathlib import Path

from model.engine.compiled.layout import CONSTANTS, COUNTER_OF, code_of
from model.engine.compiled.translate import (
    Untranslatable,
    action_form,
    predicate_form,
    receiver_form,
)
from model.protocol.compiled import RECEIVERS
from model.protocol.ledger import REPORTED
from model.protocol.rules import TABLE, Rule, rows_for
from model.protocol.state import Signal

HELPERS = Path(__file__).with_name("helpers.py")

#: Receivers of the named destinations (model.protocol.compiled.RECEIVERS), in kernel form.
KERNEL_RECEIVERS: dict[str, str] = {name: receiver_form(e) for name, e in RECEIVERS.items()}


def _enum_name(value: object) -> str:
    """The constant naming an enum value in the kernel (layout.CONSTANTS)."""
    name = f"{type(value).__name__.upper()}_{value.name}"  # type: ignore[attr-defined]
    assert CONSTANTS[name] == code_of(value)  # type: ignore[arg-type]
    return name


def kernel_form(action: str) -> str | None:
    """The action's kernel form, translated from its Python (None if it cannot be)."""
    try:
        return action_form(action)
    except Untranslatable:
        return None


def untranslatable(rule: Rule) -> list[str]:
    """Why the row's actions and predicates have no kernel form (empty: the kernel covers it)."""
    reasons = []
    for action in rule.actions:
        if action == "DEFER":
            continue
        try:
            action_form(action)
        except Untranslatable as err:
            reasons.append(str(err))
    for cond in rule.conds:
        try:
            predicate_form(cond.lstrip("!"))
        except Untranslatable as err:
            reasons.append(str(err))
    return reasons


def missing_forms(rule: Rule) -> list[str]:
    """The row's actions and predicates that have no kernel form (empty: the kernel covers it)."""
    missing = [a for a in rule.actions if a != "DEFER" and kernel_form(a) is None]
    for cond in rule.conds:
        try:
            predicate_form(cond.lstrip("!"))
        except Untranslatable:
            missing.append(cond)
    return missing


def guard_expression(rule: Rule) -> str:
    """The row's guard as one kernel expression (the same test as ``guard_holds``).

    A predicate without a kernel form is left out: the row is then chosen whenever the rest of
    its guard holds, and its body refuses (it has a missing form), so a run that reaches it
    stops with the row named rather than passing it by.
    """
    terms = []
    for name, wanted in rule.when.items():
        if isinstance(wanted, frozenset):
            codes = sorted(wanted, key=code_of)
            terms.append("(" + " or ".join(f"G[a, {name}] == {_enum_name(w)}" for w in codes) + ")")
        else:
            terms.append(f"G[a, {name}] == {_enum_name(wanted)}")
    for cond in rule.conds:
        try:
            form = predicate_form(cond.lstrip("!"))
        except Untranslatable:  # (no kernel form: the row is taken on its state alone, and refuses)
            continue
        terms.append(f"not {form}" if cond.startswith("!") else form)
    return " and ".join(terms) or "True"


def _payload_keys(rule: Rule) -> list[str]:
    """The destinations of the row that may get a payload of their own (``payload_for``)."""
    keys: list[str] = []
    for _, dest in rule.outputs:
        for key in ("left", "right", "both") if dest == "both" else (dest,):
            if dest != "self" and key not in keys:
                keys.append(key)
    return keys


def _targets(rule: Rule) -> list[str]:
    """The destinations an action names (``ctx.targets``)."""
    fixed = set(KERNEL_RECEIVERS) | {"self", "both"}
    return list(dict.fromkeys(d for _, d in rule.outputs if d not in fixed))


def row_body(index: int, rule: Rule) -> str:
    """What firing row ``index`` does, as kernel statements (agent ``a``, message ``m``)."""
    lines = [f"# row {rule.label}: {rule.source}"]
    if rule.actions == ("DEFER",):
        lines += [
            "MP[m, MNEXT] = -1.0",
            "if G[a, DQN] == 0:",
            "    G[a, DQH] = m",
            "else:",
            "    MP[G[a, DQT], MNEXT] = m",
            "G[a, DQT] = m",
            "G[a, DQN] += 1",
            "res = 0",
        ]
        return "\n".join(lines)
    assert "DEFER" not in rule.actions, f"row {rule.label}: DEFER with other actions"
    missing = untranslatable(rule)
    if missing:
        # (without the source's line numbers: an edit elsewhere in actions.py changes no kernel)
        lines += [f"# no kernel form: {re.sub(r'line [0-9]+: ', '', why)}" for why in missing]
        lines += [
            "status = ERR_UNSUPPORTED",
            "C[ERR_AGENT] = a",
            f"C[ERR_SIGNAL] = {index}",
        ]
        return "\n".join(lines)
    keys = _payload_keys(rule)
    lines += ["for f in range(NP):", "    P[OUT, f] = MP[m, f]", "P[OUT, PFIRST] = 0.0"]
    for k, key in enumerate(keys, start=1):
        lines += [f"o_{key} = {k}", f"PFS[{k}] = 0"]
    for target in _targets(rule):
        lines.append(f"t_{target} = -1")
    for action in rule.actions:
        lines.append(f"# {action}")
        lines += action_form(action).split("\n")
    for name, value in rule.updates.items():
        lines.append(f"G[a, {name}] = {_enum_name(value)}")
    for k, (signal, dest) in enumerate(rule.outputs):
        sig = _enum_name(signal)
        if dest == "self":
            assert k == len(rule.outputs) - 1, f"row {rule.label}: a self output must be last"
            lines.append(f"tail = {sig}")
            continue
        if dest == "both":
            pairs = [("G[a, LN]", "left"), ("G[a, RT]", "right")]
        else:
            pairs = [(KERNEL_RECEIVERS.get(dest, f"t_{dest}"), dest)]
        for receiver, key in pairs:
            source = f"o_{key} if PFS[o_{key}] else OUT"
            if dest == "both":
                source = f"o_{key} if PFS[o_{key}] else (o_both if PFS[o_both] else OUT)"
            lines += [
                f"rcv = {receiver}",
                "if rcv >= 0:",
                "    OB_RCV[nob] = rcv",
                f"    OB_SIG[nob] = {sig}",
                f"    OB_SRC[nob] = {source}",
                "    nob += 1",
            ]
    body = "\n".join(lines)
    for name in set(re.findall(r"\b([ot]_\w+)", body)):
        defined = f"{name} = " in body
        assert defined, f"row {rule.label}: {name} is used but the row has no such destination"
    return body


def payload_rows() -> int:
    """How many payload rows the scratch needs: OUT and every destination of one row."""
    return 1 + max(len(_payload_keys(rule)) for rule in TABLE)


def selector_source() -> str:
    """Per signal, the chain of guard tests that finds the first matching row (``r``)."""
    lines = []
    for signal in Signal:
        rows = rows_for(signal)
        if not rows:
            continue
        head = "if" if not lines else "elif"
        lines.append(f"{head} sig == {_enum_name(signal)}:")
        for j, rule in enumerate(rows):
            index = TABLE.index(rule)
            lines.append(f"    {'if' if j == 0 else 'elif'} {guard_expression(rule)}:")
            lines.append(f"        r = {index}  # {rule.label}")
    return "\n".join(lines)


def dispatch_source() -> str:
    """Per row, its body, chosen by row number."""
    lines = []
    for index, rule in enumerate(TABLE):
        lines.append(f"{'if' if index == 0 else 'elif'} r == {index}:")
        lines.append(textwrap.indent(row_body(index, rule), "    "))
    return "\n".join(lines)


def row_kernel_source(label: str) -> str:
    """What each row with this label became in the kernel: its guard and its body."""
    rows = [(i, rule) for i, rule in enumerate(TABLE) if rule.label == label]
    if not rows:
        known = ", ".join(dict.fromkeys(rule.label for rule in TABLE))
        raise ValueError(f"rule label {label!r}: expected one of {known}")
    blocks = []
    for index, rule in rows:
        signals = ", ".join(sorted(str(s) for s in rule.signals))
        blocks.append(
            f"# row {rule.label} (table row {index}): on {signals}\n"
            f"# guard: {guard_expression(rule)}\n"
            f"if r == {index}:\n" + textwrap.indent(row_body(index, rule), "    ")
        )
    return "\n\n".join(blocks)


def helpers_source() -> str:
    """The helper functions' text, as the generated module embeds it."""
    text = HELPERS.read_text()  # (read, not imported: numba loads with the first compiled run)
    return text.split("# --- kernel helpers ---", 1)[1]


TEMPLATE = (
    '"""Generated from model/protocol/rules.py by model/engine/compiled/generate.py: '
    'do not edit."""\n'
    '''# fmt: off
# ruff: noqa
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

{constants}
OUT = 0
NSLOTS = {nslots}
# states of the controller (model.protocol.controller.Controller: deliver, _drain, run_internal)
S_FIRE, S_DELIVERED, S_DRAIN, S_DRAIN_NEXT, S_DRAIN_END = 0, 1, 2, 3, 4
S_INTERNAL, S_INTERNAL_LOOP, S_INTERNAL_AFTER, S_END = 5, 6, 7, 8
MAX_INTERNAL_FIRINGS = {max_internal}
MARGIN = {margin}  # free message rows before a delivery: more than one delivery can use
DRAW_MARGIN = {draw_margin}  # unused latency draws before a delivery (random latencies)
LOG_MARGIN = {log_margin}  # free ledger records before a delivery
NOT_COUNTED = np.array([{not_counted}], dtype=np.bool_)
ROW_NONE_CODE = SIGNAL_NONE
{helpers}


@njit(cache=True)
def walk(G, leader, side, steps, nmembers):
    """The member ``steps`` hops from the leader on a side, or the end (MessageEngine.walk)."""
    current = leader
    for _ in range(min(steps, nmembers)):
        nxt = neighbour(G, current, side)
        if nxt < 0 or G[nxt, SF] == STATUS_FREE:
            break
        current = nxt
    return current


@njit(cache=True)
def chain_place(G, members, nmembers, member):
    """A member's side code (2: the leader) and hops to the leader (model.protocol.chain)."""
    if is_leader(G, member):
        return 2, 0
    side = SIDE_LEFT if G[member, A] == ALIGNMENT_LEFT else SIDE_RIGHT
    previous = -1
    current = member
    hops = 0
    while current >= 0 and hops <= nmembers:
        if is_leader(G, current):
            return side, hops
        if G[current, SF] == STATUS_FREE:
            nxt = -1
            for i in range(nmembers):
                other = members[i]
                if other != previous and (G[other, BUSY] == current or G[other, LN] == current
                                          or G[other, RT] == current):
                    nxt = other
                    break
        else:
            nxt = neighbour(G, current, inward_side(G, current))
        previous = current
        current = nxt
        hops += 1
    return -1, -1


@njit(cache=True)
def grow(MP, FREE, HD, HS, HM, C):
    """Twice the room for messages in flight or kept (rare: outside the hot path)."""
    n = MP.shape[0]
    MP2 = np.zeros((2 * n, MP.shape[1]))
    MP2[:n] = MP
    FREE2 = np.empty(2 * n, np.int64)
    HD2 = np.empty(2 * n)
    HS2 = np.empty(2 * n, np.int64)
    HM2 = np.empty(2 * n, np.int64)
    q = C[QH]
    for k in range(C[HN]):  # (a ring is unrolled from its head; a heap has its head at 0)
        j = (q + k) % n
        HD2[k] = HD[j]
        HS2[k] = HS[j]
        HM2[k] = HM[j]
    C[QH] = 0
    k = C[NFREE]
    FREE2[:k] = FREE[:k]
    for s in range(n, 2 * n):
        FREE2[k] = s
        k += 1
    C[NFREE] = k
    return MP2, FREE2, HD2, HS2, HM2


@njit(cache=True, error_model="numpy")
def kernel(mode, inject, stop, head_time, head_after, running, G, X, MP, FREE, HD, HS, HM, C, T,
           SIGC, CJ, CB, CS, RECV, FIRED, LOG, LOGT, ROWS, ROWT, PDEF, ORDQ, LINK, DRAWS,
           latmodel):
    """Fire one injected message (mode 0), deliver batches up to ``stop`` (mode 1), or run
    the internal rows of agent ``inject`` (mode 2: switch orders just handed to it)."""
    P = np.zeros((NSLOTS, NP))
    PFS = np.zeros(NSLOTS, np.int64)
    OB_RCV = np.zeros(8, np.int64)
    OB_SIG = np.zeros(8, np.int64)
    OB_SRC = np.zeros(8, np.int64)
    latency = T[LATENCY]
    floor = T[FLOOR]
    now = T[NOW]
    status = OK
    state = S_END
    fa = -1
    fm = -1
    fres = 1
    ret = S_END
    tailing = False
    norow_ok = False
    da = -1
    b0 = b1 = b2 = b3 = 0
    d0 = d1 = d2 = d3 = 0
    i0 = i1 = i2 = i3 = 0
    drain_back = S_END
    bh = -1
    icount = 0
    ilimit = 0
    first_pass = True
    while True:
        # --- the next message: the one injected, or the head of the heap -------------------
        if mode == 0:
            if not first_pass:
                break
            first_pass = False
            fa = int(MP[inject, MRCV])
            fm = inject
            ret = S_END
            state = S_FIRE
        elif mode == 2:
            if not first_pass:
                break
            first_pass = False
            da = inject
            state = S_INTERNAL
        else:
            if C[HN] == 0:
                break
            q = C[QH]  # the queue's head: 0 in a heap, the ring's start in a FIFO
            kept = 16 * G[int(MP[HM[q], MRCV]), DQN]
            if C[NFREE] < MARGIN + kept:
                status = ERR_ROOM  # (Python grows the message rows and calls again)
                break
            if latmodel != 0 and C[NDRAWN] + DRAW_MARGIN + kept > DRAWS.shape[0]:
                status = ERR_DRAWS  # (Python draws more latencies and calls again)
                break
            if C[NLOG] + LOG_MARGIN + kept > LOG.shape[0]:
                status = ERR_ROWS  # (Python grows the records' rows and calls again)
                break
            t = HD[q]
            if t > now:  # a new delivery instant: may it come before what Python runs next?
                if t > stop or t > head_time or (t == head_time and not head_after):
                    break
                if C[NROWS] >= ROWS.shape[0]:  # (room for the data row this instant may write)
                    status = ERR_ROWS
                    break
                tick = T[TICK]
                if tick <= t:  # the step ticks before it (model.step: a row when changed)
                    C[TICKS_RUN] += 1
                    if (C[NMEMBERS] != C[OBS_MEMBERS] or C[BAL] != C[OBS_BAL]
                            or C[SWITCHES] != C[OBS_SWITCHES] or running != C[OBS_RUNNING]):
                        k = C[NROWS]
                        ROWT[k] = tick
{row_writes}
                        C[NROWS] = k + 1
                        C[OBS_MEMBERS] = C[NMEMBERS]
                        C[OBS_BAL] = C[BAL]
                        C[OBS_SWITCHES] = C[SWITCHES]
                        C[OBS_RUNNING] = running
                    if tick == np.floor(tick) and t < 4503599627370496.0:
                        k = int(np.floor(t - tick)) + 1  # (integral ticks add exactly)
                        if k >= 2 and tick + (k - 1) == t:
                            C[TICKS_RUN] += 1  # the tick at the instant itself runs
                        C[STEPS] += k
                        T[TICK] = tick + k
                    else:
                        n_ticks = 0
                        while tick <= t:
                            n_ticks += 1
                            last = tick
                            tick = tick + 1.0
                        if n_ticks >= 2 and last == t:
                            C[TICKS_RUN] += 1
                        C[STEPS] += n_ticks
                        T[TICK] = tick
                now = t
                T[LAST_DELIVERY] = t
            # pop the head, ordered by (due, sequence): with one latency for all, messages are
            # due in the order sent and a FIFO ring keeps that order; otherwise a binary heap
            dm = HM[q]
            n = C[HN] - 1
            C[HN] = n
            if latmodel == 0:
                C[QH] = q + 1 if q + 1 < HD.shape[0] else 0
                # the memory the next deliveries read, asked for ahead (in a FIFO they are the
                # next ones): the message rows C[PREFETCH] places ahead, then the receiver's row
                # of the one half as far; a deep queue's rows are no longer in any cache
                far = C[PREFETCH]
                if n > far > 0:
                    j = q + far
                    if j >= HD.shape[0]:
                        j -= HD.shape[0]
                    pm = HM[j]
                    prefetch(MP, pm, 0)
                    prefetch(MP, pm, 8)
                    prefetch(MP, pm, 16)
                    prefetch(MP, pm, NMF - 1)
                if n > far // 2 > 0 and C[PREFETCH_RECEIVER]:
                    j = q + far // 2
                    if j >= HD.shape[0]:
                        j -= HD.shape[0]
                    prefetch(G, int(MP[HM[j], MRCV]), 0)
            elif n > 0:
                kd = HD[n]
                ks = HS[n]
                km = HM[n]
                i = 0
                while True:
                    c = 2 * i + 1
                    if c >= n:
                        break
                    if c + 1 < n and (HD[c + 1] < HD[c]
                                      or (HD[c + 1] == HD[c] and HS[c + 1] < HS[c])):
                        c += 1
                    if HD[c] < kd or (HD[c] == kd and HS[c] < ks):
                        HD[i] = HD[c]
                        HS[i] = HS[c]
                        HM[i] = HM[c]
                        i = c
                    else:
                        break
                HD[i] = kd
                HS[i] = ks
                HM[i] = km
            C[DELIVERED] += 1
            da = int(MP[dm, MRCV])
            b0 = G[da, SF]
            b1 = G[da, PEND]
            b2 = G[da, BUSY]
            b3 = G[da, HELD]
            fa = da
            fm = dm
            ret = S_DELIVERED
            state = S_FIRE
        # --- the controller: fire, then kept mail, then the leader's internal rows ----------
        while state != S_END:
            if state == S_FIRE:
                m = fm
                a = fa
                sig = int(MP[m, MSIG])
                snd = int(MP[m, MSND])
                ck = int(MP[m, MCK])
                cn = int(MP[m, MCN])
                r = -1
{selector}
                if r < 0:
                    if norow_ok:
                        norow_ok = False
                        FREE[C[NFREE]] = m
                        C[NFREE] += 1
                        state = S_END
                        continue
                    status = ERR_NO_ROW
                    C[ERR_AGENT] = a
                    C[ERR_SIGNAL] = sig
                    C[ERR_SENDER] = snd
                    break
                norow_ok = False
                FIRED[r] += 1
                nob = 0
                tail = -1
                res = 1
{dispatch}
                if status != OK:
                    break
                if res:
                    FREE[C[NFREE]] = m
                    C[NFREE] += 1
                # send the outbox in order (model.engine.network.Network.send)
                if C[NFREE] < nob + 1 or (latmodel != 0 and C[NDRAWN] + nob > DRAWS.shape[0]):
                    status = ERR_FULL
                    break
                for ob in range(nob):
                    C[NFREE] -= 1
                    ms = FREE[C[NFREE]]
                    rcv = OB_RCV[ob]
                    s = OB_SIG[ob]
                    src = OB_SRC[ob]
                    for f in range(NP):
                        MP[ms, f] = P[src, f]
                    MP[ms, MSIG] = s
                    MP[ms, MSND] = a
                    MP[ms, MRCV] = rcv
                    MP[ms, MCK] = ck
                    MP[ms, MCN] = cn
                    MP[ms, MNEXT] = -1.0
                    MP[ms, MSENT] = now
                    if latmodel == 0:
                        due = now + latency
                    else:
                        # (drawn ahead by Python from the model's generator, in this order:
                        # draws.LatencyDraws)
                        draw = DRAWS[C[NDRAWN]]
                        C[NDRAWN] += 1
                        if latmodel == 1:
                            draw = latency * (0.5 + draw)
                        else:
                            draw = max(floor, draw)
                        key = (a + 1) * 4294967296 + rcv
                        due = max(now + draw, LINK.get(key, now))
                        LINK[key] = due
                    seq = C[SEQ]
                    C[SEQ] = seq + 1
                    i = C[HN]
                    C[HN] = i + 1
                    if latmodel == 0:
                        i += C[QH]
                        if i >= HD.shape[0]:
                            i -= HD.shape[0]
                    while latmodel != 0 and i > 0:
                        p = (i - 1) // 2
                        if HD[p] < due or (HD[p] == due and HS[p] < seq):
                            break
                        HD[i] = HD[p]
                        HS[i] = HS[p]
                        HM[i] = HM[p]
                        i = p
                    HD[i] = due
                    HS[i] = seq
                    HM[i] = ms
                    if not NOT_COUNTED[s]:
                        C[TOTAL] += 1
                        SIGC[s] += 1
                        if ck == CAUSE_JOIN:
                            CJ[cn] += 1
                        elif ck == CAUSE_BALANCE:
                            CB[cn] += 1
                        elif ck == CAUSE_SWITCH:
                            CS[cn] += 1
                        else:
                            C[INTERNAL_SENT] += 1
                        RECV[rcv] += 1
                if not tailing:
                    fres = res
                if tail >= 0:  # a self output: fired at once (Controller._emit)
                    C[NFREE] -= 1
                    ms = FREE[C[NFREE]]
                    for f in range(NP):
                        MP[ms, f] = P[OUT, f]
                    MP[ms, MSIG] = tail
                    MP[ms, MSND] = -1.0
                    MP[ms, MRCV] = a
                    MP[ms, MCK] = ck
                    MP[ms, MCN] = cn
                    MP[ms, MNEXT] = -1.0
                    MP[ms, MSENT] = now
                    fm = ms
                    fa = a
                    tailing = True
                    continue
                tailing = False
                state = ret
            elif state == S_DELIVERED:
                if (fres == 1 and G[da, DQN] > 0
                        and (G[da, SF] != b0 or G[da, PEND] != b1 or G[da, BUSY] != b2
                             or G[da, HELD] != b3)):
                    drain_back = S_INTERNAL
                    state = S_DRAIN
                else:
                    state = S_INTERNAL
            elif state == S_DRAIN:
                if G[da, DQN] == 0:
                    state = drain_back
                else:
                    d0 = G[da, SF]
                    d1 = G[da, PEND]
                    d2 = G[da, BUSY]
                    d3 = G[da, HELD]
                    bh = G[da, DQH]
                    G[da, DQH] = -1
                    G[da, DQT] = -1
                    G[da, DQN] = 0
                    state = S_DRAIN_NEXT
            elif state == S_DRAIN_NEXT:
                if bh < 0:
                    state = S_DRAIN_END
                else:
                    fm = bh
                    bh = int(MP[bh, MNEXT])
                    fa = da
                    ret = S_DRAIN_NEXT
                    state = S_FIRE
            elif state == S_DRAIN_END:
                if (G[da, SF] == d0 and G[da, PEND] == d1 and G[da, BUSY] == d2
                        and G[da, HELD] == d3):
                    state = drain_back
                else:
                    state = S_DRAIN
            elif state == S_INTERNAL:
                if is_leader(G, da):
                    icount = 0
                    ilimit = MAX_INTERNAL_FIRINGS + 3 * G[da, NORD]
                    state = S_INTERNAL_LOOP
                else:
                    state = S_END
            elif state == S_INTERNAL_LOOP:
                if icount >= ilimit:
                    status = ERR_INTERNAL
                    C[ERR_AGENT] = da
                    break
                icount += 1
                if not is_leader(G, da):
                    state = S_END
                    continue
                i0 = G[da, SF]
                i1 = G[da, PEND]
                i2 = G[da, BUSY]
                i3 = G[da, HELD]
                C[NFREE] -= 1
                ms = FREE[C[NFREE]]
                for f in range(NP):
                    MP[ms, f] = PDEF[f]
                MP[ms, MSIG] = SIGNAL_NONE
                MP[ms, MSND] = -1.0
                MP[ms, MRCV] = da
                MP[ms, MCK] = CAUSE_INTERNAL
                MP[ms, MCN] = -1.0
                MP[ms, MNEXT] = -1.0
                MP[ms, MSENT] = now
                fm = ms
                fa = da
                norow_ok = True
                ret = S_INTERNAL_AFTER
                state = S_FIRE
            elif state == S_INTERNAL_AFTER:
                if G[da, DQN] > 0 and (G[da, SF] != i0 or G[da, PEND] != i1 or G[da, BUSY] != i2
                                       or G[da, HELD] != i3):
                    drain_back = S_INTERNAL_LOOP
                    state = S_DRAIN
                else:
                    state = S_INTERNAL_LOOP
        if status != OK:
            break
    T[NOW] = now
    return status
'''
)


#: Free message rows the kernel wants before each delivery (plus 16 per message the receiver
#: keeps): one delivery sends at most 4 per firing, and fires one row, its kept mail and at most
#: MAX_INTERNAL_FIRINGS internal rows. Short of them the kernel returns ERR_ROOM at that safe
#: point and the engine grows the rows; a firing that still runs out stops the run (ERR_FULL).
MARGIN = 4096
#: Unused latency draws the kernel wants before each delivery with random latencies (plus 16
#: per kept message), by the same count (4 sends per firing, 1 + 32 firings: 132); short of
#: them it returns ERR_DRAWS at that safe point and the engine draws more (draws.py).
DRAW_MARGIN = 256
#: Free ledger records (LOG rows: joins, balances) the kernel wants before each delivery, by
#: the same count (two records per firing at most); the data rows (ROWS), one per delivery
#: instant at most, it wants one of. Short of either, ERR_ROWS at that safe point, and the
#: engine doubles both (KernelState.grow_records).
LOG_MARGIN = 256


def row_writes() -> str:
    """The data row the kernel writes: each reported value from the counter that keeps it."""
    return "\n".join(f"ROWS[k, {i}] = C[{COUNTER_OF[name]}]" for i, name in enumerate(REPORTED))


def kernel_module_source() -> str:
    """The whole generated module: constants, helpers, the kernel with the table inside."""
    from model.protocol.controller import MAX_INTERNAL_FIRINGS
    from model.protocol.state import NOT_MESSAGES

    not_counted = ", ".join("True" if s in NOT_MESSAGES else "False" for s in Signal)
    constants = "\n".join(f"{name} = {value}" for name, value in sorted(CONSTANTS.items()))
    return TEMPLATE.format(
        constants=constants,
        nslots=payload_rows(),
        max_internal=MAX_INTERNAL_FIRINGS,
        margin=MARGIN,
        draw_margin=DRAW_MARGIN,
        log_margin=LOG_MARGIN,
        not_counted=not_counted,
        helpers=helpers_source(),
        row_writes=textwrap.indent(row_writes(), " " * 24),
        selector=textwrap.indent(selector_source(), " " * 16),
        dispatch=textwrap.indent(dispatch_source(), " " * 16),
    )


def source_digest() -> str:
    """A short hash of the generated module (its file name changes with its content)."""
    return hashlib.sha256(kernel_module_source().encode()).hexdigest()[:12]
