"""The kernel form of each action and guard predicate, translated from its one Python source.

The actions of ``model.protocol.actions`` are written once, in Python over the agent, the
message, the outgoing payload and the ledger. This module reads their source (``ast``) and
writes the same steps as numba statements over the arrays of ``layout``: an agent's state
variable becomes its column of ``G`` (``agent.busy_with`` is ``G[a, BUSY]``), a payload field
its column of the payload row (``ctx.out.a`` is ``P[OUT, PA]``), an address a row number
(``None`` is -1), a side or an enum value its code, a ledger call the kernel helper that keeps
the same book (``helpers.py``). It knows a restricted Python: assignments, ``if``/``elif``/
``else``, an early ``return``, ``for`` over a literal tuple (unrolled), ``del`` of a counter's
side, arithmetic, comparisons, ``and``/``or``/``not``, conditional expressions, ``any`` over a
counter's values, and calls of ``max``, ``min``, ``abs``, ``int``, ``float``, ``bool``,
``set_counts`` and the module's own helpers (inlined). Anything else raises ``Untranslatable``
with what it met; the row is then compiled to a refusal that names it (``generate.row_body``).
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
from dataclasses import dataclass
from enum import Enum
from functools import cache
from typing import Any

from model.engine.compiled.layout import CONSTANTS, code_of
from model.protocol import actions as actions_module
from model.protocol import agents as agents_module
from model.protocol.messages import Payload


class Untranslatable(ValueError):
    """A construct of an action or predicate the translator has no kernel form for."""


# --- the vocabulary: agent state, payload fields, ledger books ------------------------------

#: The agent's state as the kernel keeps it: attribute -> (column of G, kind). Kinds: ``bool``
#: (0/1), ``int``, ``addr`` (a row, -1 for None), ``side`` (SIDE_LEFT/SIDE_RIGHT, NOSIDE), or an
#: enum class (its code, -1 for None).
AGENT_STATE: dict[str, tuple[str, Any]] = {
    "SF": ("SF", "Status"),
    "R": ("R", "Role"),
    "A": ("A", "Alignment"),
    "RN": ("RN", "NeighbourRole"),
    "B": ("B", "Balance"),
    "F": ("F", "Formation"),
    "left_n": ("LN", "addr"),
    "right_n": ("RT", "addr"),
    "busy_with": ("BUSY", "addr"),
    "link_from": ("LINKFROM", "addr"),
    "held": ("HELD", "bool"),
    "switching": ("SWITCHING", "bool"),
    "pending_side": ("PEND", "side"),
    "left_count": ("LC", "int"),
    "right_count": ("RC", "int"),
    "last_counted_join": ("LCJ", "int"),
    "switch_target": ("TARGET", "Formation"),
    "epoch": ("EPOCH", "int"),
}
#: Agent properties and methods, as the helpers that mirror them (``a`` is the agent's row).
AGENT_CALLS: dict[str, tuple[str, str]] = {  # name -> (helper call, kind of its value)
    "is_leader": ("is_leader(G, {a})", "bool"),
    "inward_side": ("inward_side(G, {a})", "side"),
    "outward_side": ("outward_side(G, {a})", "side"),
    "join_side": ("join_side(G, {a})", "side"),
}
AGENT_METHODS: dict[str, tuple[str, str]] = {  # name -> (helper call, kind of its value)
    "neighbour": ("neighbour(G, {a}, {0})", "addr"),
    "set_neighbour": ("set_neighbour(G, {a}, {0}, {1})", "none"),
    "side_of": ("side_of(G, {a}, {0})", "side"),
    "move_by": ("move_by(X, {a}, {0}, {1})", "none"),
    "place": ("place_at(G, X, {a}, {0}, {1})", "none"),  # (an offset: a pair)
}
#: Agent properties the translator inlines from their source in ``agents.py``.
INLINED_PROPERTIES = ("ready",)

#: The ledger's books (``model.protocol.ledger.Ledger``) as the kernel helpers that keep them:
#: method -> (helper call, the kind of cause it returns or None).
LEDGER_CALLS: dict[str, tuple[str, str | None]] = {
    "record_join": ("record_join(LOG, LOGT, C, {a}, sig, now)", None),
    "record_balance": ("record_balance(G, LOG, LOGT, C, {a}, now)", "CAUSE_BALANCE"),
    "note_new_leader": ("note_new_leader(C, {a})", None),
    "note_takeover": ("note_takeover(C, {a})", None),
    "record_switch_order": ("record_switch_order(C)", "CAUSE_SWITCH"),
    "record_switch_start": ("record_switch_start(C)", None),
}

#: Payload fields as columns of a payload row (``offset`` is a pair, with a flag).
PAYLOAD_COLUMNS: dict[str, str] = {
    "a": "PA",
    "b": "PB",
    "c": "PC",
    "i_left": "PIL",
    "i_right": "PIR",
    "counted": "PCOUNTED",
    "side": "PSIDE",
    "ln": "PLN",
    "rn": "PRN",
    "address": "PADDR",
    "imbalance": "PIMB",
    "formation": "PFORM",
    "first": "PFIRST",
    "epoch": "PEPOCH",
}
PAIR_FIELDS = {"offset": ("POX", "POY", "PHASOFF")}


def _payload_kinds() -> dict[str, str]:
    """Each payload field's kind, from the Payload dataclass's annotations."""
    plain = {"float": "float", "int": "int", "bool": "bool", "str": "side"}  # (a str is a side)
    kinds = {}
    for f in dataclasses.fields(Payload):
        hint = str(f.type)
        if hint in plain:
            kinds[f.name] = plain[hint]
        elif hint.startswith("FormationAgent"):
            kinds[f.name] = "addr"
        elif hint.startswith("Formation"):
            kinds[f.name] = "Formation"
        else:
            kinds[f.name] = "pair"
    return kinds


PAYLOAD_KINDS = _payload_kinds()
SIDE_CODES = {"left": "SIDE_LEFT", "right": "SIDE_RIGHT", "": "NOSIDE"}
CAUSE_CODES = {"join": "CAUSE_JOIN", "balance": "CAUSE_BALANCE", "switch": "CAUSE_SWITCH"}
NULLABLE = {"addr", "side", "none"}


# --- values ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Val:
    """A scalar value: its kernel expression and its kind."""

    text: str
    kind: str  # int float bool addr side none str, or an enum class's name


@dataclass(frozen=True)
class Ref:
    """A reference to something the kernel has no scalar for: the agent, a payload row, ..."""

    what: str  # ctx agent msg payload ledger cause pair counter orders census targets payload_for
    row: str = ""  # the agent's row, a payload's array and row, a cause's (kind, number)
    array: str = ""
    items: tuple = ()


AGENT = Ref("agent", "a")
MSG = Ref("msg")
CTX = Ref("ctx")
OUT = Ref("payload", "OUT", "P")


def _enum_name(value: Enum) -> str:
    """The constant naming an enum value in the kernel (layout.CONSTANTS)."""
    name = f"{type(value).__name__.upper()}_{value.name}"
    assert CONSTANTS[name] == code_of(value)
    return name


def _is_enum_kind(kind: str) -> bool:
    return kind[:1].isupper()


# --- the translator -------------------------------------------------------------------------
class Translator:
    """Kernel statements for one action (or one expression), with its locals prefixed."""

    def __init__(
        self, prefix: str, scope: dict[str, Any] | None = None, module: Any = actions_module
    ) -> None:
        self.prefix = prefix
        self.scope: dict[str, Any] = {} if scope is None else scope
        self.lines: list[str] = []
        self.temps = 0
        self.globals = vars(module)

    # statements ---------------------------------------------------------------------------
    def emit(self, line: str, depth: int) -> None:
        """One line of kernel code, indented."""
        self.lines.append("    " * depth + line)

    def block(self, body: list[ast.stmt], depth: int) -> None:
        """A list of statements; an ``if`` that returns makes the rest its ``else``."""
        body = [s for s in body if not _is_docstring(s)]
        for k, stmt in enumerate(body):
            if isinstance(stmt, ast.Return):
                if stmt.value is not None:
                    raise Untranslatable(f"line {stmt.lineno}: return with a value")
                if k != len(body) - 1:
                    raise Untranslatable(f"line {stmt.lineno}: code after return")
                return
            if (
                isinstance(stmt, ast.If)
                and stmt.body
                and isinstance(stmt.body[-1], ast.Return)
                and not stmt.orelse
            ):
                test = self.cond(stmt.test)
                self.emit(f"if {test}:", depth)
                start = len(self.lines)
                self.block(stmt.body, depth + 1)
                if len(self.lines) == start:
                    self.emit("pass", depth + 1)
                rest = body[k + 1 :]
                if rest:
                    self.emit("else:", depth)
                    start = len(self.lines)
                    self.block(rest, depth + 1)
                    if len(self.lines) == start:
                        self.emit("pass", depth + 1)
                return
            self.stmt(stmt, depth)

    def stmt(self, stmt: ast.stmt, depth: int) -> None:
        """One statement."""
        where = f"line {stmt.lineno}"
        if isinstance(stmt, ast.Assign):
            if len(stmt.targets) > 1:  # a = b = value: evaluate once
                value = self.scalar(stmt.value)
                temp = self.temp(value, depth)
                for target in stmt.targets:
                    self.assign(target, temp, depth)
                return
            target = stmt.targets[0]
            if isinstance(target, ast.Tuple):
                values = self.unpack(stmt.value, len(target.elts))
                if all(isinstance(v, Ref) for v in values):
                    for t, v in zip(target.elts, values, strict=True):
                        self.assign(t, v, depth)
                    return
                temps = [v if isinstance(v, Ref) else self.temp(v, depth) for v in values]
                for t, v in zip(target.elts, temps, strict=True):
                    self.assign(t, v, depth)
                return
            self.assign(target, self.value(stmt.value, depth), depth)
        elif isinstance(stmt, ast.AugAssign):
            self.augassign(stmt, depth)
        elif isinstance(stmt, ast.If):
            self.emit(f"if {self.cond(stmt.test)}:", depth)
            self.body(stmt.body, depth + 1)
            orelse = stmt.orelse
            while len(orelse) == 1 and isinstance(orelse[0], ast.If):
                self.emit(f"elif {self.cond(orelse[0].test)}:", depth)
                self.body(orelse[0].body, depth + 1)
                orelse = orelse[0].orelse
            if orelse:
                self.emit("else:", depth)
                self.body(orelse, depth + 1)
        elif isinstance(stmt, ast.For):
            if not isinstance(stmt.target, ast.Name) or stmt.orelse:
                raise Untranslatable(f"{where}: a for loop but over one name, without else")
            items = self.unpack(stmt.iter, None)
            for item in items:  # unrolled: the loop variable is each item in turn
                self.scope[stmt.target.id] = item
                self.body(stmt.body, depth)
        elif isinstance(stmt, ast.Expr):
            if not isinstance(stmt.value, ast.Call):
                raise Untranslatable(f"{where}: an expression statement that is not a call")
            value = self.call(stmt.value, depth)
            if isinstance(value, Val) and value.text:
                self.emit(value.text, depth)
            elif isinstance(value, Ref) and value.what == "cause":
                self.emit(value.array, depth)  # (a ledger call whose cause is not used)
        elif isinstance(stmt, ast.Delete):
            for target in stmt.targets:
                cell = self.subscript_target(target)
                self.emit(f"{cell} = 0", depth)
        elif isinstance(stmt, ast.Pass):
            self.emit("pass", depth)
        else:
            raise Untranslatable(f"{where}: {type(stmt).__name__} statement")

    def body(self, stmts: list[ast.stmt], depth: int) -> None:
        """A nested block (never empty in the kernel)."""
        start = len(self.lines)
        self.block(stmts, depth)
        if len(self.lines) == start:
            self.emit("pass", depth)

    def temp(self, value: Val, depth: int) -> Val:
        """The value computed once into a fresh local."""
        self.temps += 1
        name = f"{self.prefix}_t{self.temps}"
        self.emit(f"{name} = {value.text}", depth)
        return Val(name, value.kind)

    def assign(self, target: ast.expr, value: Val | Ref, depth: int) -> None:
        """``target = value``."""
        where = f"line {target.lineno}"
        if isinstance(target, ast.Name):
            if isinstance(value, Ref):
                self.scope[target.id] = value  # an alias: no code
                return
            name = f"{self.prefix}_{target.id}"
            self.emit(f"{name} = {value.text}", depth)
            self.scope[target.id] = Val(name, value.kind)
            return
        if isinstance(target, ast.Attribute):
            owner = self.value(target.value, depth)
            if not isinstance(owner, Ref):
                raise Untranslatable(f"{where}: an attribute of a scalar")
            if owner.what == "agent":
                self.agent_store(owner, target.attr, value, depth, where)
                return
            if owner.what == "payload":
                self.payload_store(owner, target.attr, value, depth, where)
                return
            if owner.what == "ctx" and target.attr == "out":
                self.new_payload(OUT, value, depth, where)
                for name, bound in list(self.scope.items()):
                    if bound == OUT:  # (an alias of the old payload, which Python still holds)
                        self.scope[name] = Ref("stale")
                return
            if owner.what == "ctx" and target.attr == "cause":
                if not (isinstance(value, Ref) and value.what == "cause"):
                    raise Untranslatable(f"{where}: ctx.cause set to what is no cause")
                if value.row != "ck":
                    self.emit(f"ck = {value.row}", depth)
                if value.array != "cn":
                    self.emit(f"cn = {value.array}", depth)
                return
            raise Untranslatable(f"{where}: setting {owner.what}.{target.attr}")
        if isinstance(target, ast.Subscript):
            owner = self.value(target.value, depth)
            key = _constant_key(target)
            if isinstance(owner, Ref) and owner.what == "targets" and key is not None:
                self.emit(f"t_{key} = {self.as_code(value, where).text}", depth)
                return
            if isinstance(owner, Ref) and owner.what == "payload_for" and key is not None:
                self.new_payload(Ref("payload", f"o_{key}", "P"), value, depth, where)
                return
            cell = self.subscript_target(target)
            self.emit(f"{cell} = {self.as_code(value, where).text}", depth)
            return
        raise Untranslatable(f"{where}: assignment to {type(target).__name__}")

    def augassign(self, stmt: ast.AugAssign, depth: int) -> None:
        """``target op= value`` on a column, a payload field, a counter's side or a local."""
        where = f"line {stmt.lineno}"
        op = _BINOPS.get(type(stmt.op))
        if op is None:
            raise Untranslatable(f"{where}: operator {type(stmt.op).__name__}")
        value = self.scalar(stmt.value)
        target = stmt.target
        if isinstance(target, ast.Name):
            bound = self.scope.get(target.id)
            if not isinstance(bound, Val) or not bound.text.startswith(self.prefix):
                raise Untranslatable(f"{where}: {target.id} {op}= on what is no local")
            self.emit(f"{bound.text} {op}= {value.text}", depth)
            return
        if isinstance(target, ast.Attribute):
            owner = self.value(target.value, depth)
            if isinstance(owner, Ref) and owner.what == "payload":
                column = PAYLOAD_COLUMNS.get(target.attr)
                if column is None or PAYLOAD_KINDS[target.attr] not in ("int", "float"):
                    raise Untranslatable(f"{where}: payload.{target.attr} {op}=")
                self.emit(f"{owner.array}[{owner.row}, {column}] {op}= {value.text}", depth)
                return
            if isinstance(owner, Ref) and owner.what == "agent":
                column, kind = self.agent_column(target.attr, where)
                if kind != "int":
                    raise Untranslatable(f"{where}: agent.{target.attr} {op}= (not a count)")
                self.emit(f"G[{owner.row}, {column}] {op}= {value.text}", depth)
                return
            raise Untranslatable(f"{where}: {op}= on an attribute of {owner}")
        self.emit(f"{self.subscript_target(target)} {op}= {value.text}", depth)

    def subscript_target(self, target: ast.expr) -> str:
        """The cell a subscript names: a counter's side (``agent.awaiting[side]``)."""
        where = f"line {target.lineno}"
        if not isinstance(target, ast.Subscript):
            raise Untranslatable(f"{where}: {type(target).__name__} as a target")
        owner = self.value(target.value, 0)
        if not (isinstance(owner, Ref) and owner.what == "counter"):
            raise Untranslatable(f"{where}: a subscript of what is no counter")
        side = self.scalar(target.slice)
        if side.kind != "side":
            raise Untranslatable(f"{where}: a counter's key that is no side")
        left, right = owner.items
        if side.text == "SIDE_LEFT":
            return f"G[{owner.row}, {left}]"
        if side.text == "SIDE_RIGHT":
            return f"G[{owner.row}, {right}]"
        return f"G[{owner.row}, {left} + {side.text}]"  # (the two columns side by side)

    def agent_column(self, attr: str, where: str) -> tuple[str, str]:
        """The column and kind of an agent's state variable."""
        if attr not in AGENT_STATE:
            raise Untranslatable(f"{where}: agent.{attr} has no column in the kernel")
        return AGENT_STATE[attr]

    def agent_store(self, owner: Ref, attr: str, value: Val | Ref, depth: int, where: str) -> None:
        """``agent.attr = value``."""
        if attr == "awaiting":
            if not (isinstance(value, Ref) and value.what == "new_counter"):
                raise Untranslatable(f"{where}: agent.awaiting set to what is no empty Counter")
            self.emit(f"G[{owner.row}, AWL] = 0", depth)
            self.emit(f"G[{owner.row}, AWR] = 0", depth)
            return
        if attr == "switch_cause":
            if not (isinstance(value, Ref) and value.what == "cause"):
                raise Untranslatable(f"{where}: switch_cause set to what is no cause")
            self.emit(f"G[{owner.row}, SCK] = {value.array}", depth)  # (a switch's number)
            return
        column, kind = self.agent_column(attr, where)
        self.emit(f"G[{owner.row}, {column}] = {self.convert(value, kind, where)}", depth)

    def payload_store(
        self, owner: Ref, attr: str, value: Val | Ref, depth: int, where: str
    ) -> None:
        """``payload.attr = value``."""
        if attr in PAIR_FIELDS:
            x, y, flag = PAIR_FIELDS[attr]
            if isinstance(value, Val) and value.kind == "none":
                self.emit(f"{owner.array}[{owner.row}, {flag}] = 0.0", depth)
                return
            first, second = self.pair(value, where)
            self.emit(f"{owner.array}[{owner.row}, {flag}] = 1.0", depth)
            self.emit(f"{owner.array}[{owner.row}, {x}] = {first.text}", depth)
            self.emit(f"{owner.array}[{owner.row}, {y}] = {second.text}", depth)
            return
        column = PAYLOAD_COLUMNS.get(attr)
        if column is None:
            raise Untranslatable(f"{where}: payload.{attr} has no column in the kernel")
        text = self.convert(value, PAYLOAD_KINDS[attr], where, floats=True)
        self.emit(f"{owner.array}[{owner.row}, {column}] = {text}", depth)

    def new_payload(self, slot: Ref, value: Val | Ref, depth: int, where: str) -> None:
        """A payload row set to a new ``Payload(...)`` (its values computed first)."""
        if not (isinstance(value, Ref) and value.what == "new_payload"):
            raise Untranslatable(f"{where}: a payload set to what is no new Payload(...)")
        fields = [(k, v if isinstance(v, Ref) else self.temp(v, depth)) for k, v in value.items]
        if slot.row == "OUT":
            self.emit("P[OUT, :] = PDEF", depth)
        else:
            self.emit(f"fresh(P, PFS, PDEF, {slot.row})", depth)
        for name, field_value in fields:
            self.payload_store(slot, name, field_value, depth, where)

    def convert(self, value: Val | Ref, kind: str, where: str, floats: bool = False) -> str:
        """A value as the code a column of this kind holds."""
        if isinstance(value, Ref):
            if value.what == "agent":
                return value.row
            raise Untranslatable(f"{where}: storing {value.what}")
        if value.kind == "none":
            if kind not in NULLABLE and not _is_enum_kind(kind):
                raise Untranslatable(f"{where}: None into a {kind}")
            return "-1"
        if kind == "bool":
            if value.text in ("True", "False"):
                return {"True": "1", "False": "0"}[value.text] + (".0" if floats else "")
            return f"(1 if {value.text} else 0)"
        if kind == "int" or kind in NULLABLE or _is_enum_kind(kind):
            if value.kind == "float" and not floats:
                return f"int({value.text})"
            return value.text
        return value.text

    def as_code(self, value: Val | Ref, where: str) -> Val:
        """A value as a scalar (the agent as its row)."""
        if isinstance(value, Ref):
            if value.what == "agent":
                return Val(value.row, "addr")
            raise Untranslatable(f"{where}: {value.what} as a value")
        if value.kind == "none":
            return Val("-1", "none")
        return value

    # expressions ---------------------------------------------------------------------------
    def scalar(self, node: ast.expr) -> Val:
        """An expression that must be a scalar."""
        return self.as_code(self.value(node, 0), f"line {node.lineno}")

    def cond(self, node: ast.expr) -> str:
        """An expression as a kernel condition."""
        return self.bool_of(node, f"line {node.lineno}").text

    def truth(self, value: Val, where: str) -> str:
        """Python truthiness of a scalar, as the kernel tests it."""
        if value.kind == "bool":
            return value.text
        if value.kind in ("int", "float"):
            return f"({value.text} != 0)"
        raise Untranslatable(f"{where}: the truth of a {value.kind}")

    def value(self, node: ast.expr, depth: int = 0) -> Val | Ref:
        """An expression's value."""
        where = f"line {node.lineno}"
        if isinstance(node, ast.Constant):
            return _constant(node.value, where)
        if isinstance(node, ast.Name):
            return self.name(node.id, where)
        if isinstance(node, ast.Attribute):
            return self.attribute(node, where)
        if isinstance(node, ast.Subscript):
            return self.subscript(node, where)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        if isinstance(node, ast.BoolOp):
            op = " and " if isinstance(node.op, ast.And) else " or "
            return Val("(" + op.join(self.cond(v) for v in node.values) + ")", "bool")
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.Not):
                return Val(f"(not {self.cond(node.operand)})", "bool")
            if isinstance(node.op, ast.USub):
                operand = self.scalar(node.operand)
                return Val(f"(-{operand.text})", operand.kind)
            raise Untranslatable(f"{where}: unary {type(node.op).__name__}")
        if isinstance(node, ast.BinOp):
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise Untranslatable(f"{where}: operator {type(node.op).__name__}")
            left, right = self.scalar(node.left), self.scalar(node.right)
            if {left.kind, right.kind} - {"int", "float"}:
                raise Untranslatable(f"{where}: arithmetic on {left.kind}, {right.kind}")
            kind = "float" if "float" in (left.kind, right.kind) or op == "/" else "int"
            return Val(f"({left.text} {op} {right.text})", kind)
        if isinstance(node, ast.Compare):
            return self.compare(node, where)
        if isinstance(node, ast.IfExp):
            body, orelse = self.value(node.body), self.value(node.orelse)
            test = self.cond(node.test)
            body, orelse = self.as_code(body, where), self.as_code(orelse, where)
            kind = body.kind if body.kind != "none" else orelse.kind
            if "float" in (body.kind, orelse.kind):
                kind = "float"
            return Val(f"({body.text} if {test} else {orelse.text})", kind)
        if isinstance(node, ast.Tuple):
            return Ref("tuple", items=tuple(self.value(e) for e in node.elts))
        raise Untranslatable(f"{where}: {type(node).__name__} expression")

    def name(self, name: str, where: str) -> Val | Ref:
        """A local, an alias, or a module constant."""
        if name in self.scope:
            bound = self.scope[name]
            if isinstance(bound, Ref) and bound.what == "stale":
                raise Untranslatable(f"{where}: {name} is the payload ctx.out was before")
            return bound
        if name in ("LEFT", "RIGHT"):
            return Val(SIDE_CODES[self.globals[name]], "side")
        raise Untranslatable(f"{where}: the name {name}")

    def attribute(self, node: ast.Attribute, where: str) -> Val | Ref:
        """``owner.attr``."""
        if isinstance(node.value, ast.Name) and node.value.id not in self.scope:
            owner_obj = self.globals.get(node.value.id)
            if isinstance(owner_obj, type) and issubclass(owner_obj, Enum):
                return Val(_enum_name(owner_obj[node.attr]), owner_obj.__name__)
        owner = self.value(node.value)
        attr = node.attr
        if not isinstance(owner, Ref):
            raise Untranslatable(f"{where}: .{attr} of a scalar")
        if owner.what == "ctx":
            refs = {"agent": AGENT, "msg": MSG, "out": OUT, "ledger": Ref("ledger")}
            refs |= {"targets": Ref("targets"), "payload_for": Ref("payload_for")}
            if attr == "cause":
                return Ref("cause", "ck", "cn")
            if attr in refs:
                return refs[attr]
            raise Untranslatable(f"{where}: ctx.{attr}")
        if owner.what == "msg":
            if attr == "signal":
                return Val("sig", "Signal")
            if attr == "sender":
                return Val("snd", "addr")
            if attr == "payload":
                return Ref("payload", "m", "MP")
            if attr == "cause":
                return Ref("cause", "int(MP[m, MCK])", "int(MP[m, MCN])")
            raise Untranslatable(f"{where}: msg.{attr}")
        if owner.what == "payload":
            return self.payload_load(owner, attr, where)
        if owner.what == "agent":
            return self.agent_load(owner, attr, where)
        raise Untranslatable(f"{where}: .{attr} of {owner.what}")

    def payload_load(self, owner: Ref, attr: str, where: str) -> Val | Ref:
        """``payload.attr``."""
        cell = f"{owner.array}[{owner.row}, {{}}]"
        if attr in PAIR_FIELDS:
            x, y, _ = PAIR_FIELDS[attr]
            return Ref("tuple", items=(Val(cell.format(x), "float"), Val(cell.format(y), "float")))
        column = PAYLOAD_COLUMNS.get(attr)
        if column is None:
            raise Untranslatable(f"{where}: payload.{attr} has no column in the kernel")
        kind = PAYLOAD_KINDS[attr]
        if kind == "float":
            return Val(cell.format(column), "float")
        if kind == "bool":
            return Val(f"({cell.format(column)} != 0.0)", "bool")
        return Val(f"int({cell.format(column)})", kind)

    def agent_load(self, owner: Ref, attr: str, where: str) -> Val | Ref:
        """``agent.attr``."""
        row = owner.row
        if attr in AGENT_CALLS:
            text, kind = AGENT_CALLS[attr]
            return Val(text.format(a=row), kind)
        if attr in INLINED_PROPERTIES:
            return self.inline_property(attr, owner, where)
        if attr == "awaiting":
            return Ref("counter", row, items=("AWL", "AWR"))
        if attr == "orders":
            return Ref("orders", row)
        if attr == "census":
            return Ref("census", row)
        if attr == "deferred":
            return Ref("deferred", row)
        if attr == "offset":
            return Ref("tuple", items=(Val(f"X[{row}, 0]", "float"), Val(f"X[{row}, 1]", "float")))
        if attr == "switch_cause":
            return Ref("cause", "CAUSE_SWITCH", f"G[{row}, SCK]")
        column, kind = self.agent_column(attr, where)
        if kind == "bool":
            return Val(f"(G[{row}, {column}] != 0)", "bool")
        return Val(f"G[{row}, {column}]", kind)

    def inline_property(self, name: str, owner: Ref, where: str) -> Val:
        """A property of the agent whose body is one ``return``, translated in place."""
        node = _agent_property(name)
        if node is None:
            raise Untranslatable(f"{where}: agent.{name}: no single-return property")
        inner = Translator(f"{self.prefix}_{name}", {"self": owner}, agents_module)
        return inner.scalar(node)

    def subscript(self, node: ast.Subscript, where: str) -> Val | Ref:
        """``x[k]``: a cause's kind or number, a pair's item, a counter's side."""
        owner = self.value(node.value)
        if isinstance(owner, Ref) and owner.what in ("cause", "tuple"):
            key = node.slice
            if not (isinstance(key, ast.Constant) and key.value in (0, 1)):
                raise Untranslatable(f"{where}: an index that is not 0 or 1")
            if owner.what == "tuple":
                return owner.items[key.value]
            return Val(owner.row, "cause") if key.value == 0 else Val(owner.array, "int")
        if isinstance(owner, Ref) and owner.what == "counter":
            return Val(self.subscript_target(node), "int")
        key = _constant_key(node)
        if isinstance(owner, Ref) and owner.what == "targets" and key is not None:
            return Val(f"t_{key}", "addr")
        raise Untranslatable(f"{where}: a subscript of {getattr(owner, 'what', 'a scalar')}")

    def compare(self, node: ast.Compare, where: str) -> Val:
        """A comparison (chains become ``and``)."""
        terms = []
        left = self.value(node.left)
        for op, right_node in zip(node.ops, node.comparators, strict=True):
            right = self.value(right_node)
            terms.append(self.compare_pair(left, op, right, where))
            left = right
        return Val(terms[0] if len(terms) == 1 else "(" + " and ".join(terms) + ")", "bool")

    def compare_pair(self, left: Val | Ref, op: ast.cmpop, right: Val | Ref, where: str) -> str:
        """One comparison."""
        if isinstance(op, (ast.In, ast.NotIn)):
            if not (isinstance(right, Ref) and right.what == "tuple"):
                raise Untranslatable(f"{where}: 'in' over what is no literal tuple")
            tests = [self.compare_pair(left, ast.Eq(), item, where) for item in right.items]
            text = "(" + " or ".join(tests) + ")"
            return text if isinstance(op, ast.In) else f"(not {text})"
        lhs, rhs = self.as_code(left, where), self.as_code(right, where)
        if "cause" in (lhs.kind, rhs.kind) and "str" in (lhs.kind, rhs.kind):
            lhs, rhs = (_cause_code(v, where) for v in (lhs, rhs))
        if isinstance(op, (ast.Is, ast.IsNot)):
            equal = isinstance(op, ast.Is)
            if rhs.kind == "none" or lhs.kind == "none":
                other = lhs if rhs.kind == "none" else rhs
                return f"({other.text} {'<' if equal else '>='} 0)"
            return f"({lhs.text} {'==' if equal else '!='} {rhs.text})"
        symbol = _CMPOPS.get(type(op))
        if symbol is None:
            raise Untranslatable(f"{where}: comparison {type(op).__name__}")
        if "str" in (lhs.kind, rhs.kind):
            raise Untranslatable(f"{where}: a comparison with a string")
        return f"({lhs.text} {symbol} {rhs.text})"

    def unpack(self, node: ast.expr, count: int | None) -> list[Val | Ref]:
        """The items of a literal tuple or a pair."""
        value = self.value(node)
        if not (isinstance(value, Ref) and value.what == "tuple"):
            raise Untranslatable(f"line {node.lineno}: unpacking what is no literal tuple")
        if count is not None and len(value.items) != count:
            raise Untranslatable(f"line {node.lineno}: unpacking {len(value.items)} into {count}")
        return list(value.items)

    def pair(self, value: Val | Ref, where: str) -> tuple[Val, Val]:
        """The two numbers of a pair (an offset)."""
        if not (isinstance(value, Ref) and value.what == "tuple" and len(value.items) == 2):
            raise Untranslatable(f"{where}: what is no pair of numbers")
        return tuple(self.as_code(v, where) for v in value.items)  # type: ignore[return-value]

    def call(self, node: ast.Call, depth: int) -> Val | Ref:
        """A call: a builtin, a method of the agent or the ledger, a helper of the module."""
        where = f"line {node.lineno}"
        func = node.func
        if isinstance(func, ast.Attribute):
            return self.method_call(node, func, depth, where)
        if not isinstance(func, ast.Name):
            raise Untranslatable(f"{where}: a call of {type(func).__name__}")
        name = func.id
        if node.keywords and name != "Payload":
            raise Untranslatable(f"{where}: keyword arguments to {name}")
        if name == "Payload":
            if node.args:
                raise Untranslatable(f"{where}: Payload with positional arguments")
            items = tuple((k.arg, self.value(k.value)) for k in node.keywords)
            return Ref("new_payload", items=items)
        if name == "Counter" and not node.args:
            return Ref("new_counter")
        if name == "any" and len(node.args) == 1 and isinstance(node.args[0], ast.GeneratorExp):
            return self.any_of(node.args[0], where)
        if name in ("max", "min", "abs"):
            args = [self.scalar(a) for a in node.args]
            kind = "float" if any(a.kind == "float" for a in args) else args[0].kind
            return Val(f"{name}({', '.join(a.text for a in args)})", kind)
        if name in ("int", "float") and len(node.args) == 1:
            return Val(f"{name}({self.scalar(node.args[0]).text})", name)
        if name == "bool" and len(node.args) == 1:
            return self.bool_of(node.args[0], where)
        if name == "set_counts" and len(node.args) == 2:
            agent = self.value(node.args[0])
            if agent != AGENT:
                raise Untranslatable(f"{where}: set_counts of another agent")
            return Val(f"set_counts(G, a, {self.scalar(node.args[1]).text})", "none")
        helper = _module_function(name)
        if helper is None:
            raise Untranslatable(f"{where}: a call of {name}")
        return self.inline_function(helper, node, depth, where)

    def method_call(self, node: ast.Call, func: ast.Attribute, depth: int, where: str) -> Val | Ref:
        """``owner.method(args)``."""
        owner = self.value(func.value)
        name = func.attr
        if not isinstance(owner, Ref):
            raise Untranslatable(f"{where}: a method of a scalar")
        if owner.what == "agent" and name in AGENT_METHODS:
            text, kind = AGENT_METHODS[name]
            args: list[str] = []
            for arg in node.args:
                value = self.value(arg)
                if isinstance(value, Ref) and value.what == "tuple":
                    args += [v.text for v in self.pair(value, where)]
                else:
                    args.append(self.as_code(value, where).text)
            return Val(text.format(*args, a=owner.row), kind)
        if owner.what == "ledger" and name in LEDGER_CALLS:
            text, cause = LEDGER_CALLS[name]
            if any(self.value(arg) not in (AGENT, MSG) for arg in node.args):
                raise Untranslatable(f"{where}: ledger.{name} of another agent")
            if cause is None:
                return Val(text.format(a="a"), "none")
            return Ref("cause", cause, text.format(a="a"))
        if owner.what == "orders" and name == "popleft" and not node.args:
            return Val(f"pop_order(G, C, ORDQ, {owner.row})", "Formation")
        if owner.what == "counter" and name == "values":
            cells = (Val(f"G[{owner.row}, {c}]", "int") for c in owner.items)
            return Ref("tuple", items=tuple(cells))
        raise Untranslatable(f"{where}: {owner.what}.{name}()")

    def bool_of(self, node: ast.expr, where: str) -> Val:
        """``bool(x)``: the orders held, a census under way, or a scalar's truth."""
        value = self.value(node)
        if isinstance(value, Ref) and value.what == "orders":
            return Val(f"(G[{value.row}, NORD] > 0)", "bool")
        if isinstance(value, Ref) and value.what == "census":
            return Val(f"(G[{value.row}, CENSUS] != 0)", "bool")
        if isinstance(value, Ref) and value.what == "deferred":
            return Val(f"(G[{value.row}, DQN] > 0)", "bool")
        return Val(self.truth(self.as_code(value, where), where), "bool")

    def any_of(self, gen: ast.GeneratorExp, where: str) -> Val:
        """``any(test for v in items)`` over a literal tuple or a counter's values, unrolled."""
        if len(gen.generators) != 1 or gen.generators[0].ifs or gen.generators[0].is_async:
            raise Untranslatable(f"{where}: a generator but over one iterable, without if")
        comp = gen.generators[0]
        if not isinstance(comp.target, ast.Name):
            raise Untranslatable(f"{where}: a generator over more than one name")
        items = self.unpack(comp.iter, None)
        tests = []
        for item in items:
            self.scope[comp.target.id] = item
            tests.append(self.cond(gen.elt))
        del self.scope[comp.target.id]
        return Val("(" + " or ".join(tests) + ")", "bool")

    def inline_function(self, func: ast.FunctionDef, node: ast.Call, depth: int, where: str) -> Val:
        """A helper of the actions module, its body inlined with its arguments bound."""
        params = [a.arg for a in func.args.args]
        if len(params) != len(node.args) or func.args.defaults:
            raise Untranslatable(f"{where}: {func.name} called with other arguments")
        inner = Translator(f"{self.prefix}_{func.name.strip('_')}", {})
        inner.lines = self.lines
        for param, arg in zip(params, node.args, strict=True):
            value = self.value(arg)
            inner.scope[param] = value if isinstance(value, Ref) else self.temp(value, depth)
        returns = [s for s in func.body if isinstance(s, ast.Return) and s.value is not None]
        if returns:
            raise Untranslatable(f"{where}: {func.name} returns a value")
        inner.block(func.body, depth)
        return Val("", "none")


_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Mod: "%", ast.FloorDiv: "//"}
_CMPOPS = {ast.Eq: "==", ast.NotEq: "!=", ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">="}


def _constant(value: object, where: str) -> Val:
    """A literal's kernel form."""
    if value is None:
        return Val("-1", "none")
    if isinstance(value, bool):
        return Val(str(value), "bool")
    if isinstance(value, int):
        return Val(str(value), "int")
    if isinstance(value, float):
        return Val(repr(value), "float")
    if isinstance(value, str):
        return Val(repr(value), "str")
    raise Untranslatable(f"{where}: the literal {value!r}")


def _cause_code(value: Val, where: str) -> Val:
    """A cause kind named by its string, as its code."""
    if value.kind != "str":
        return value
    name = value.text.strip("'\"")
    if name not in CAUSE_CODES:
        raise Untranslatable(f"{where}: the cause kind {name!r}")
    return Val(CAUSE_CODES[name], "cause")


def _constant_key(node: ast.Subscript) -> str | None:
    key = node.slice
    return key.value if isinstance(key, ast.Constant) and isinstance(key.value, str) else None


def _is_docstring(stmt: ast.stmt) -> bool:
    return isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Constant)


# --- the sources ----------------------------------------------------------------------------
@cache
def _module_tree(module: Any) -> ast.Module:
    return ast.parse(inspect.getsource(module))


def _module_function(name: str) -> ast.FunctionDef | None:
    """A function of the actions module, by name."""
    for node in _module_tree(actions_module).body:
        if isinstance(node, ast.FunctionDef) and node.name == name:
            return node
    return None


def _agent_property(name: str) -> ast.expr | None:
    """The one returned expression of a FormationAgent property."""
    for node in _module_tree(agents_module).body:
        if isinstance(node, ast.ClassDef) and node.name == "FormationAgent":
            for item in node.body:
                if isinstance(item, ast.FunctionDef) and item.name == name:
                    body = [s for s in item.body if not _is_docstring(s)]
                    if len(body) == 1 and isinstance(body[0], ast.Return) and body[0].value:
                        return body[0].value
    return None


def _prefix(action: str) -> str:
    return "v_" + re.sub(r"\W", "_", action.lower())


@cache
def action_form(action: str) -> str:
    """The kernel statements of one action, or ``Untranslatable`` naming what stops it."""
    function = actions_module.ACTIONS[action]
    values = getattr(function, "values", None)
    if values is not None:  # a payload setter (actions._setter): its values are its form
        tr = Translator(_prefix(action))
        for name, value in values.items():
            tr.payload_store(OUT, name, _constant(value, "setter"), 0, f"setter {action}")
        return "\n".join(tr.lines)
    node = _module_function(function.__name__)
    if node is None:
        raise Untranslatable(f"{action}: its function {function.__name__} is not in actions.py")
    params = [a.arg for a in node.args.args]
    if params != ["ctx"]:
        raise Untranslatable(f"{action}: its function takes {params}, not (ctx)")
    tr = Translator(_prefix(action), {"ctx": CTX})
    try:
        tr.block(node.body, 0)
    except Untranslatable as err:
        raise Untranslatable(f"{action} ({function.__name__}, {err})") from None
    return "\n".join(tr.lines) or "pass"


@cache
def _predicate_nodes() -> dict[str, ast.Lambda]:
    """The guard predicates of actions.PREDICATES, as the lambdas written there."""
    for node in _module_tree(actions_module).body:
        if (
            isinstance(node, ast.AnnAssign)
            and isinstance(node.target, ast.Name)
            and node.target.id == "PREDICATES"
            and isinstance(node.value, ast.Dict)
        ):
            return {
                k.value: v
                for k, v in zip(node.value.keys, node.value.values, strict=True)
                if isinstance(k, ast.Constant) and isinstance(v, ast.Lambda)
            }
    raise Untranslatable("actions.PREDICATES: no literal dict of lambdas")


@cache
def predicate_form(name: str) -> str:
    """The kernel expression of one guard predicate, or ``Untranslatable``."""
    node = _predicate_nodes().get(name)
    if node is None:
        raise Untranslatable(f"predicate {name}: not a lambda in actions.PREDICATES")
    params = [a.arg for a in node.args.args]
    tr = Translator("v_pred", dict(zip(params, (AGENT, MSG), strict=True)))
    try:
        return tr.cond(node.body)
    except Untranslatable as err:
        raise Untranslatable(f"predicate {name} ({err})") from None


def receiver_form(expression: str) -> str:
    """A receiver of ``model.protocol.compiled.RECEIVERS`` (Python over agent and msg)."""
    tr = Translator("v_rcv", {"agent": AGENT, "msg": MSG})
    return tr.scalar(ast.parse(expression, mode="eval").body).text
