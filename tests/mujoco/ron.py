"""A small reader of RON (Rusty Object Notation) for the project's scenario files and robot
configuration, independent of the Rust loaders (the MuJoCo plant reads the same files on its own).

Supported: `//` and `/* */` comments; named and unnamed structs and tuples `Name(a: 1, b: 2)`,
`(1, 2)`; lists `[...]`; maps `{k: v}`; strings with escapes; integers and floats; `true`,
`false`; `Some(x)`, `None`; bare identifiers (enum variants). Every value remembers its line and
column, and every error names `file:line:col`.
"""
from dataclasses import dataclass, field


class RonError(Exception):
    """A syntax or schema error at `path:line:col`."""

    def __init__(self, path, line, col, message):
        super().__init__(f"{path}:{line}:{col}: {message}" if line else f"{path}: {message}")
        self.path, self.line, self.col, self.message = path, line, col, message


@dataclass
class Node:
    """A parsed value with its place. `kind`: struct, tuple, list, map, str, num, bool, none,
    some, ident. Structs keep `name` (or None) and `fields` (an ordered dict of Nodes); tuples and
    lists keep `items`; maps keep `pairs`."""
    kind: str
    line: int
    col: int
    value: object = None
    name: str = None
    fields: dict = field(default_factory=dict)
    items: list = field(default_factory=list)
    pairs: list = field(default_factory=list)


class _Parser:
    def __init__(self, path, text):
        self.path, self.s, self.i = path, text, 0

    def where(self, i=None):
        i = self.i if i is None else i
        line = self.s.count("\n", 0, i) + 1
        col = i - (self.s.rfind("\n", 0, i) + 1) + 1
        return line, col

    def fail(self, message, i=None):
        line, col = self.where(i)
        raise RonError(self.path, line, col, message)

    def skip(self):
        s = self.s
        while self.i < len(s):
            c = s[self.i]
            if c in " \t\r\n":
                self.i += 1
            elif s.startswith("//", self.i):
                j = s.find("\n", self.i)
                self.i = len(s) if j < 0 else j + 1
            elif s.startswith("/*", self.i):
                j = s.find("*/", self.i + 2)
                if j < 0:
                    self.fail("unterminated block comment")
                self.i = j + 2
            else:
                break

    def peek(self):
        self.skip()
        return self.s[self.i] if self.i < len(self.s) else ""

    def expect(self, c):
        if self.peek() != c:
            got = self.s[self.i] if self.i < len(self.s) else "end of file"
            self.fail(f"expected `{c}`, found `{got}`")
        self.i += 1

    def ident(self):
        self.skip()
        j = self.i
        while j < len(self.s) and (self.s[j].isalnum() or self.s[j] == "_"):
            j += 1
        if j == self.i or self.s[self.i].isdigit():
            return None
        name, self.i = self.s[self.i:j], j
        return name

    def value(self):
        c = self.peek()
        line, col = self.where()
        if c == "":
            self.fail("expected a value, found end of file")
        if c == '"':
            return Node("str", line, col, self.string())
        if c == "[":
            self.i += 1
            items = self.seq("]")
            return Node("list", line, col, items=items)
        if c == "{":
            self.i += 1
            pairs = []
            while self.peek() != "}":
                k = self.value()
                self.expect(":")
                pairs.append((k, self.value()))
                if self.peek() != ",":
                    break
                self.i += 1
            self.expect("}")
            return Node("map", line, col, pairs=pairs)
        if c == "(":
            return self.paren(None, line, col)
        if c in "+-.0123456789":
            return Node("num", line, col, self.number())
        name = self.ident()
        if name is None:
            self.fail(f"unexpected `{c}`")
        if name in ("true", "false"):
            return Node("bool", line, col, name == "true")
        if name == "None":
            return Node("none", line, col)
        if name in ("inf", "NaN"):
            return Node("num", line, col, float(name.lower()))
        if self.peek() == "(":
            if name == "Some":
                self.i += 1
                inner = self.value()
                self.expect(")")
                return Node("some", line, col, inner)
            return self.paren(name, line, col)
        return Node("ident", line, col, name)

    def paren(self, name, line, col):
        """`(` a struct with fields or a tuple; `name` is the struct's name if it had one."""
        self.expect("(")
        save = self.i
        key = self.ident()
        if key is not None and self.peek() == ":":
            fields = {}
            self.i = save
            while self.peek() != ")":
                kl, kc = self.where()
                k = self.ident()
                if k is None:
                    self.fail("expected a field name")
                if k in fields:
                    raise RonError(self.path, kl, kc, f"duplicate field `{k}`")
                self.expect(":")
                v = self.value()
                v.key_line, v.key_col = kl, kc
                fields[k] = v
                if self.peek() != ",":
                    break
                self.i += 1
            self.expect(")")
            return Node("struct", line, col, name=name, fields=fields)
        self.i = save
        items = self.seq(")")
        if name is not None:
            return Node("struct", line, col, name=name, items=items)
        return Node("tuple", line, col, items=items)

    def seq(self, close):
        items = []
        while self.peek() != close:
            items.append(self.value())
            if self.peek() != ",":
                break
            self.i += 1
        self.expect(close)
        return items

    def string(self):
        self.i += 1
        out = []
        esc = {"n": "\n", "t": "\t", "r": "\r", '"': '"', "\\": "\\", "0": "\0"}
        while True:
            if self.i >= len(self.s):
                self.fail("unterminated string")
            c = self.s[self.i]
            self.i += 1
            if c == '"':
                return "".join(out)
            if c == "\\":
                e = self.s[self.i:self.i + 1]
                if e not in esc:
                    self.fail(f"unknown escape `\\{e}`", self.i - 1)
                out.append(esc[e])
                self.i += 1
            else:
                out.append(c)

    def number(self):
        j = self.i
        s = self.s
        while j < len(s) and (s[j].isalnum() or s[j] in "+-._"):
            if s[j] in "+-" and j > self.i and s[j - 1] not in "eE":
                break
            j += 1
        text = s[self.i:j].replace("_", "")
        try:
            v = int(text) if text.lstrip("+-").isdigit() else float(text)
        except ValueError:
            self.fail(f"`{text}` is not a number")
        self.i = j
        return v


def parse(path, text):
    """Parse one RON value (the whole file) into a `Node`."""
    p = _Parser(path, text)
    v = p.value()
    if p.peek() != "":
        p.fail("unexpected text after the value")
    return v


def load(path):
    """Parse a RON file; errors are `RonError` (`path:line:col: message`)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise RonError(path, 0, 0, f"cannot read: {e.strerror}") from None
    return parse(path, text)
