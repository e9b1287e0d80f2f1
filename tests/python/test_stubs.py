"""The type stubs (python/frdac/*.pyi, read from the source tree) against the runtime module.

(a) every public runtime name of a submodule, and every public method and property of its public
classes, is in the stub; (b) every public name of a stub exists at runtime with the same kind
(class, function, method, read-only @property); (c) the parameters agree (names, order, kinds,
defaults) with inspect.signature for the functions written in Python and with the signature line
pybind11 puts first in __doc__ for the bound ones. The annotations are then checked on real values
(the dtypes of the returned arrays, the arity of the overloads' tuples), and the checker itself is
shown to fail on a stub with a missing name or a wrong parameter name.
"""
import ast
import functools
import importlib.util
import inspect
import os
import re
import types
from pathlib import Path

import numpy as np
import pytest

import frdac

SUBMODULES = ["io", "phantom", "proximity", "registration", "control", "study"]

P = inspect.Parameter
NO_DEFAULT = object()  # the parameter has no default
UNKNOWN = object()  # a default that is not a literal (`...` in a stub, an opaque repr at runtime)


def stub_path(name):
    root = os.environ.get("FRDAC_SOURCE_DIR")
    base = Path(root) if root else Path(__file__).resolve().parents[2]
    return base / "python" / "frdac" / f"{name}.pyi"


@functools.lru_cache(maxsize=None)
def parse_stub(name):
    path = stub_path(name)
    assert path.is_file(), f"missing stub {path}"
    return ast.parse(path.read_text(), filename=str(path))


# --- the stub side ---------------------------------------------------------------------------------


def decorators(fn):
    return [ast.unparse(d) for d in fn.decorator_list]


def is_property(fn):
    return "property" in decorators(fn)


def is_overload(fn):
    return any(d in ("overload", "typing.overload") for d in decorators(fn))


class Scope:
    """The names a module or class body of a stub defines."""

    def __init__(self, body):
        self.functions, self.classes, self.variables, self.all = {}, {}, {}, None
        for node in body:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                self.functions.setdefault(node.name, []).append(node)
            elif isinstance(node, ast.ClassDef):
                self.classes[node.name] = node
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                self.variables[node.target.id] = node.annotation
            elif isinstance(node, ast.Assign):
                for t in node.targets:
                    if isinstance(t, ast.Name) and t.id == "__all__":
                        self.all = ast.literal_eval(node.value)
                    elif isinstance(t, ast.Name):
                        self.variables[t.id] = None

    def names(self):
        return set(self.functions) | set(self.classes) | set(self.variables)

    def properties(self):
        return {n for n, defs in self.functions.items() if any(is_property(d) for d in defs)}

    def setters(self):
        return {d.split(".")[0] for defs in self.functions.values() for f in defs for d in decorators(f)
                if d.endswith(".setter")}


def literal_default(node):
    try:
        value = ast.literal_eval(node)
    except ValueError:
        return UNKNOWN
    return UNKNOWN if value is Ellipsis else value


def stub_params(fn, method):
    """[(name, kind, default)] of a stub def, without `self` for a method."""
    a = fn.args
    positional = [(x, P.POSITIONAL_ONLY) for x in a.posonlyargs] + [(x, P.POSITIONAL_OR_KEYWORD) for x in a.args]
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    out = [(x.arg, kind, NO_DEFAULT if d is None else literal_default(d)) for (x, kind), d in zip(positional, defaults)]
    if a.vararg:
        out.append((a.vararg.arg, P.VAR_POSITIONAL, NO_DEFAULT))
    out += [(x.arg, P.KEYWORD_ONLY, NO_DEFAULT if d is None else literal_default(d))
            for x, d in zip(a.kwonlyargs, a.kw_defaults)]
    if a.kwarg:
        out.append((a.kwarg.arg, P.VAR_KEYWORD, NO_DEFAULT))
    if method and "staticmethod" not in decorators(fn):
        assert out and out[0][0] in ("self", "cls"), f"stub line {fn.lineno}: a method without self"
        out = out[1:]
    return out


def untyped(fn, method):
    """The parts of a stub def without an annotation."""
    a = fn.args
    args = a.posonlyargs + a.args + a.kwonlyargs + [x for x in (a.vararg, a.kwarg) if x]
    if method and args and "staticmethod" not in decorators(fn):
        args = args[1:]
    missing = [x.arg for x in args if x.annotation is None]
    return missing + (["return"] if fn.returns is None else [])


# --- the runtime side ------------------------------------------------------------------------------


class SignatureError(Exception):
    pass


def split_top_level(text):
    """Splits at the commas outside brackets and quotes."""
    parts, cur, depth, quote = [], [], 0, None
    for i, ch in enumerate(text):
        if quote:
            if ch == quote and text[i - 1] != "\\":
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
            continue
        cur.append(ch)
    if "".join(cur).strip():
        parts.append("".join(cur))
    return [p.strip() for p in parts]


def closing_paren(text, start):
    depth, quote = 0, None
    for i in range(start, len(text)):
        ch = text[i]
        if quote:
            if ch == quote and text[i - 1] != "\\":
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
            if depth == 0:
                return i
    raise SignatureError(f"unbalanced signature line {text!r}")


def runtime_default(text):
    if text in ("inf", "-inf", "nan"):
        return float(text)
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return UNKNOWN


def pybind_params(obj, name):
    """[(name, kind, default)] from the first line of a pybind11 __doc__, e.g.
    "query(self: M, p0: object, radius: float, max_clearance: float = inf) -> QueryResult"."""
    first = (obj.__doc__ or "").lstrip().split("\n", 1)[0]
    if not first.startswith(name + "("):
        raise SignatureError(f"no pybind11 signature line at the top of __doc__ (overloaded?): {first!r}")
    end = closing_paren(first, len(name))
    out, kind = [], P.POSITIONAL_OR_KEYWORD
    for part in split_top_level(first[len(name) + 1:end]):
        if part == "/":
            out = [(n, P.POSITIONAL_ONLY, d) for n, _, d in out]
            continue
        if part == "*":
            kind = P.KEYWORD_ONLY
            continue
        head, _, default = part.partition(" = ")
        pname = head.split(":", 1)[0].strip()
        if pname.startswith("**"):
            out.append((pname[2:], P.VAR_KEYWORD, NO_DEFAULT))
        elif pname.startswith("*"):
            out.append((pname[1:], P.VAR_POSITIONAL, NO_DEFAULT))
            kind = P.KEYWORD_ONLY
        else:
            out.append((pname, kind, runtime_default(default) if default else NO_DEFAULT))
    return out


def runtime_params(obj, name, method):
    """(params, source): inspect.signature for Python functions, else the pybind11 __doc__ line."""
    if inspect.isfunction(obj) or inspect.ismethod(obj):
        params = [(p.name, p.kind, NO_DEFAULT if p.default is p.empty else p.default)
                  for p in inspect.signature(obj).parameters.values()]
        source = "inspect.signature"
    else:
        params = pybind_params(obj, name)
        source = "the pybind11 signature"
    if method and params and params[0][0] == "self":
        params = params[1:]
    return params, source


# --- the comparison --------------------------------------------------------------------------------


def compare_params(where, stub, runtime, source, overloaded):
    names_s, names_r = [p[0] for p in stub], [p[0] for p in runtime]
    if names_s != names_r:
        return [f"{where}: parameters {names_s} in the stub, {names_r} in {source}"]
    problems = []
    for (n, ks, ds), (_, kr, dr) in zip(stub, runtime):
        # An overload may make a flag keyword-only and drop its default (the Literal[True] idiom).
        if ks != kr and not (overloaded and ks == P.KEYWORD_ONLY and kr == P.POSITIONAL_OR_KEYWORD):
            problems.append(f"{where}: '{n}' is {ks.description} in the stub, {kr.description} in {source}")
        if ds is NO_DEFAULT and dr is not NO_DEFAULT and not overloaded:
            problems.append(f"{where}: '{n}' has a default in {source}, none in the stub")
        elif ds is not NO_DEFAULT and dr is NO_DEFAULT:
            problems.append(f"{where}: '{n}' has a default in the stub, none in {source}")
        elif ds is not NO_DEFAULT and ds is not UNKNOWN:
            if dr is UNKNOWN:
                problems.append(f"{where}: '{n}': the runtime default is not a literal, write ... in the stub")
            elif type(ds) is not type(dr) or ds != dr:
                problems.append(f"{where}: '{n}' defaults to {ds!r} in the stub, {dr!r} in {source}")
    return problems


def function_problems(where, obj, name, defs, method):
    problems = []
    overloaded = len(defs) > 1
    for d in defs:
        if overloaded and not is_overload(d):
            problems.append(f"{where}: stub line {d.lineno} redefines it without @overload")
        if untyped(d, method):
            problems.append(f"{where}: stub line {d.lineno} leaves {untyped(d, method)} unannotated")
    try:
        runtime, source = runtime_params(obj, name, method)
    except SignatureError as e:
        return problems + [f"{where}: {e}"]
    for d in defs:
        problems += compare_params(f"{where} (stub line {d.lineno})", stub_params(d, method), runtime, source,
                                   overloaded)
    return problems


def has_constructor(cls):
    init = vars(cls).get("__init__")
    if init is None:
        return False
    return inspect.isfunction(init) or (init.__doc__ or "").lstrip().startswith("__init__(")


def class_problems(where, cls, scope):
    problems = []
    members = {n: v for n, v in vars(cls).items() if not n.startswith("_")}
    stub_public = {n for n in scope.names() if not n.startswith("_")}
    props, setters = scope.properties(), scope.setters()
    for n in sorted(set(members) - stub_public):
        problems.append(f"{where}.{n}: at runtime, not in the stub")
    for n in sorted(stub_public - {n for n in dir(cls) if not n.startswith("_")}):
        problems.append(f"{where}.{n}: in the stub, not at runtime")
    for n in sorted(set(members) & stub_public):
        v = members[n]
        if isinstance(v, property):
            if n not in props:
                problems.append(f"{where}.{n}: a property at runtime, not an @property in the stub")
            elif v.fset is None and n in setters:
                problems.append(f"{where}.{n}: read-only at runtime, a setter in the stub")
            elif v.fset is not None and n not in setters:
                problems.append(f"{where}.{n}: writable at runtime, read-only in the stub")
            elif any(d.returns is None for d in scope.functions[n]):
                problems.append(f"{where}.{n}: the property has no type in the stub")
        elif callable(v):
            if n not in scope.functions or n in props:
                problems.append(f"{where}.{n}: a method at runtime, not a method in the stub")
            else:
                problems += function_problems(f"{where}.{n}", v, n, scope.functions[n], method=True)
        elif n not in scope.variables:
            problems.append(f"{where}.{n}: an attribute at runtime, not in the stub")
    if "__init__" in scope.functions:
        if not has_constructor(cls):
            problems.append(f"{where}.__init__: in the stub, but the class has no constructor at runtime")
        else:
            problems += function_problems(f"{where}.__init__", vars(cls)["__init__"], "__init__",
                                          scope.functions["__init__"], method=True)
    elif has_constructor(cls):
        problems.append(f"{where}.__init__: a constructor at runtime, no __init__ in the stub")
    for n in sorted(scope.names()):
        if n.startswith("__") and n != "__init__" and not hasattr(cls, n):
            problems.append(f"{where}.{n}: in the stub, not at runtime")
    return problems


def module_problems(modname, tree=None):
    """Every disagreement between the stub of frdac.<modname> and the runtime module."""
    runtime = getattr(frdac, modname)
    stub = Scope((tree or parse_stub(modname)).body)
    public_rt = {n for n in dir(runtime) if not n.startswith("_")}
    public_stub = {n for n in stub.names() if not n.startswith("_")}
    problems = [f"{modname}.{n}: at runtime, not in the stub" for n in sorted(public_rt - public_stub)]
    problems += [f"{modname}.{n}: in the stub, not at runtime" for n in sorted(public_stub - public_rt)]
    rt_all = getattr(runtime, "__all__", None)
    if rt_all is not None and sorted(stub.all or []) != sorted(rt_all):
        problems.append(f"{modname}.__all__: {stub.all} in the stub, {sorted(rt_all)} at runtime")
    for n in sorted(public_rt & public_stub):
        obj, where = getattr(runtime, n), f"{modname}.{n}"
        if inspect.isclass(obj):
            if n not in stub.classes:
                problems.append(f"{where}: a class at runtime, not a class in the stub")
            else:
                problems += class_problems(where, obj, Scope(stub.classes[n].body))
        elif callable(obj):
            if n not in stub.functions:
                problems.append(f"{where}: a function at runtime, not a function in the stub")
            else:
                problems += function_problems(where, obj, n, stub.functions[n], method=False)
        elif n not in stub.variables:
            problems.append(f"{where}: a variable at runtime, not in the stub")
    return problems


# --- (a), (b), (c) ---------------------------------------------------------------------------------


@pytest.mark.parametrize("modname", SUBMODULES)
def test_the_stub_matches_the_runtime_module(modname):
    problems = module_problems(modname)
    assert not problems, "\n".join(problems)


def test_every_submodule_has_a_stub_and_every_stub_a_module():
    runtime = {n for n in dir(frdac) if not n.startswith("_") and inspect.ismodule(getattr(frdac, n))}
    assert runtime == set(SUBMODULES)
    stubs = {p.stem for p in stub_path("__init__").parent.glob("*.pyi")}
    assert stubs == set(SUBMODULES) | {"__init__"}
    assert (stub_path("__init__").parent / "py.typed").is_file()


def test_the_package_stub_reexports_the_submodules_and_the_version():
    tree = parse_stub("__init__")
    scope = Scope(tree.body)
    reexported = {a.name for node in tree.body if isinstance(node, ast.ImportFrom) and node.level == 1
                  and node.module is None for a in node.names if a.asname == a.name}
    assert reexported == set(SUBMODULES), "write `from . import X as X` for every submodule"
    public = {n for n in dir(frdac) if not n.startswith("_")}
    assert public <= reexported | scope.names()
    assert ast.unparse(scope.variables["__version__"]) == "str"
    assert isinstance(frdac.__version__, str)
    assert sorted(scope.all) == sorted(frdac.__all__)


@pytest.mark.parametrize("modname", SUBMODULES + ["__init__"])
def test_every_annotation_resolves(modname):
    """Each annotation evaluates (no typo such as np.float46), with the stub's own imports and classes."""
    tree = parse_stub(modname)
    ns = {}
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)) and getattr(node, "level", 0) == 0:
            exec(compile(ast.Module([node], []), str(stub_path(modname)), "exec"), ns)
    ns.update({n: type(n, (), {}) for n in Scope(tree.body).classes})
    annotations = [n.annotation for n in ast.walk(tree) if isinstance(n, (ast.arg, ast.AnnAssign)) and n.annotation]
    annotations += [n.returns for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.returns]
    for a in annotations:
        try:
            eval(compile(ast.Expression(a), str(stub_path(modname)), "eval"), ns)
        except Exception as e:  # noqa: BLE001 (any failure is the finding)
            pytest.fail(f"{modname}.pyi line {a.lineno}: {ast.unparse(a)}: {type(e).__name__}: {e}")


def test_the_briefed_return_types():
    """The dicts are dict[str, Any]; the flag overloads return 2-/3-tuples, an array / a 3-tuple."""
    def returns(modname, qual):
        scope = Scope(parse_stub(modname).body)
        *cls, name = qual.split(".")
        if cls:
            scope = Scope(scope.classes[cls[0]].body)
        return [d for d in scope.functions[name]]

    for modname, qual in [("registration", "register"), ("registration", "Tracker.update"), ("study", "run")]:
        assert [ast.unparse(d.returns) for d in returns(modname, qual)] == ["dict[str, Any]"], qual

    def arity(node):
        return len(node.slice.elts) if ast.unparse(node).startswith("tuple[") else 1

    for modname, qual, flag, arity_false, arity_true in [("phantom", "generate", "labels", 2, 3),
                                                         ("proximity", "Model.query_many", "return_points", 1, 3)]:
        seen = set()
        for d in returns(modname, qual):
            ann = {x.arg: ast.unparse(x.annotation) for x in d.args.args + d.args.kwonlyargs if x.annotation}[flag]
            if ann in ("Literal[False]", "Literal[True]"):
                assert is_overload(d)
                assert arity(d.returns) == (arity_true if ann == "Literal[True]" else arity_false), ast.unparse(d)
                seen.add(ann)
        assert seen == {"Literal[False]", "Literal[True]"}, f"{qual}: overloads on Literal[True]/Literal[False]"


# --- the annotations on real values ----------------------------------------------------------------


STUB_CLASSES = {n: m for m in SUBMODULES for n in Scope(parse_stub(m).body).classes}


def matches(node, value):
    """Whether `value` is of the stub annotation `node` (the subset of typing the stubs use)."""
    if isinstance(node, ast.Constant) and node.value is None:
        return value is None
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
        return matches(node.left, value) or matches(node.right, value)
    if isinstance(node, ast.Name):
        if node.id == "Any":
            return True
        if node.id == "int":
            return isinstance(value, int) and not isinstance(value, bool)
        if node.id in ("float", "str", "bool"):
            return type(value) is {"float": float, "str": str, "bool": bool}[node.id]
        if node.id in STUB_CLASSES:
            return type(value).__name__ == node.id
    if isinstance(node, ast.Subscript):
        head = ast.unparse(node.value)
        args = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
        if head == "NDArray":
            return isinstance(value, np.ndarray) and value.dtype == np.dtype(getattr(np, args[0].attr))
        if head == "tuple":
            return isinstance(value, tuple) and len(value) == len(args) and all(map(matches, args, value))
        if head == "dict":
            return isinstance(value, dict) and all(matches(args[0], k) and matches(args[1], v)
                                                   for k, v in value.items())
        if head == "Literal":
            return value in [ast.literal_eval(a) for a in args]
    raise AssertionError(f"the test does not know the annotation {ast.unparse(node)}")


def describe(value):
    if isinstance(value, np.ndarray):
        return f"ndarray[{value.dtype}]{value.shape}"
    if isinstance(value, tuple):
        return "(" + ", ".join(map(describe, value)) + ")"
    return type(value).__name__


def stub_defs(modname, qual):
    scope = Scope(parse_stub(modname).body)
    *cls, name = qual.split(".")
    if cls:
        scope = Scope(scope.classes[cls[0]].body)
    return scope.functions[name]


def accepts(fn, kwargs, method):
    """Whether a stub def takes these keyword arguments (the Literal-annotated ones by value)."""
    args = fn.args.args[1:] if method else fn.args.args
    params = {x.arg: x for x in args + fn.args.kwonlyargs}
    if set(kwargs) - set(params):
        return False
    with_default = {p[0] for p in stub_params(fn, method) if p[2] is not NO_DEFAULT}
    for n, x in params.items():
        if n not in kwargs:
            if n not in with_default:
                return False
        elif ast.unparse(x.annotation).startswith("Literal[") and not matches(x.annotation, kwargs[n]):
            return False
    return True


def checked(modname, qual, fn, **kwargs):
    """fn(**kwargs), its result checked against the stub overload a type checker picks (the first
    one that accepts the call)."""
    method = "." in qual
    chosen = next((d for d in stub_defs(modname, qual) if accepts(d, kwargs, method)), None)
    assert chosen is not None, f"{modname}.{qual}: no stub signature accepts the keywords {sorted(kwargs)}"
    value = fn(**kwargs)
    if not qual.endswith("__init__"):
        assert matches(chosen.returns, value), (
            f"{modname}.{qual}({', '.join(kwargs)}) returned {describe(value)}; "
            f"the stub (line {chosen.lineno}) says {ast.unparse(chosen.returns)}")
    return value


def check_properties(modname, obj, checked_classes):
    cls = type(obj).__name__
    scope = Scope(Scope(parse_stub(modname).body).classes[cls].body)
    for n in sorted(scope.properties()):
        (d,) = scope.functions[n]
        value = getattr(obj, n)
        assert matches(d.returns, value), (
            f"{modname}.{cls}.{n} is {describe(value)}; the stub says {ast.unparse(d.returns)}")
    checked_classes.add(cls)


def test_the_annotations_hold_on_real_values(tmp_path):
    props = set()
    V, F = checked("phantom", "generate", frdac.phantom.generate, triangles=1000)
    checked("phantom", "generate", frdac.phantom.generate, triangles=1000, labels=False)
    V, F, L = checked("phantom", "generate", frdac.phantom.generate, triangles=1000, seed=0, labels=True)
    d = checked("phantom", "Deformation.__init__", frdac.phantom.Deformation, V=V, F=F, labels=L, level="fast")
    checked("phantom", "Deformation.vertices_at", d.vertices_at, t=0.25)
    checked("phantom", "Deformation.level_at", d.level_at, t=0.25)
    checked("phantom", "Deformation.scale_at", d.scale_at, t=0.25)
    check_properties("phantom", d, props)

    mesh, cloud = str(tmp_path / "m.ply"), str(tmp_path / "c.ply")
    checked("io", "write_mesh", frdac.io.write_mesh, path=mesh, V=V, F=F)
    checked("io", "read_mesh", frdac.io.read_mesh, path=mesh)
    checked("io", "write_cloud", frdac.io.write_cloud, path=cloud, P=V, normals=V)
    checked("io", "read_cloud", frdac.io.read_cloud, path=cloud, units="m")
    checked("io", "write_cloud", frdac.io.write_cloud, path=cloud, P=V)
    assert checked("io", "read_cloud", frdac.io.read_cloud, path=cloud)[1] is None
    checked("io", "metres_per", frdac.io.metres_per, units="mm")

    m = checked("proximity", "Model.__init__", frdac.proximity.Model, V=V, F=F)
    checked("proximity", "Model.update", m.update, V=V)
    checked("proximity", "Model.update_pose", m.update_pose, s=1.0, R=np.eye(3), t=np.zeros(3))
    checked("proximity", "Model.rebuild", m.rebuild)
    p0, p1 = V[:8] * 1.1, V[:8] * 1.2
    r = checked("proximity", "Model.query", m.query, p0=p0[0], p1=p1[0], radius=0.001)
    check_properties("proximity", r, props)
    check_properties("proximity", m, props)
    checked("proximity", "Model.query_many", m.query_many, P0=p0, P1=p1, radius=0.001)
    checked("proximity", "Model.query_many", m.query_many, P0=p0, P1=p1, radius=0.001, return_points=False)
    checked("proximity", "Model.query_many", m.query_many, P0=p0, P1=p1, radius=np.full(8, 0.001),
            max_clearance=0.05, return_points=True)
    checked("proximity", "Model.reset_warm_start", m.reset_warm_start)
    checked("proximity", "brute_force", frdac.proximity.brute_force, V=V, F=F, p0=p0[0], p1=p1[0], radius=0.001)

    tr = checked("registration", "Tracker.__init__", frdac.registration.Tracker, model=V)
    checked("registration", "Tracker.update", tr.update, points=V[:400])
    checked("registration", "Tracker.request_reextraction", tr.request_reextraction)
    checked("registration", "Tracker.reset", tr.reset)
    check_properties("registration", tr, props)
    checked("registration", "register", frdac.registration.register, source=V, target=V[:600], seed=3)

    c = checked("control", "DissipativeController.__init__", frdac.control.DissipativeController)
    out = checked("control", "DissipativeController.step", c.step, v_pen=[0.0, 0.0, 1.0], v_mov=[0.0, 0.0, 1.0],
                  p_tip=[0.0, 0.0, 0.0], d_min=0.005)
    check_properties("control", out, props)
    check_properties("control", c, props)
    check_properties("control", c.ledger, props)
    checked("control", "DissipativeController.reset", c.reset)
    s = checked("control", "VirtualSurgeon.__init__", frdac.control.VirtualSurgeon, epsilon=0.015)
    checked("control", "VirtualSurgeon.update_target", s.update_target, targets=V[:3], tip=V[0])
    checked("control", "VirtualSurgeon.step", s.step, tip=V[0], target=V[1], violation=False, f_ac=np.zeros(3))
    check_properties("control", s, props)
    checked("control", "VirtualSurgeon.reset", s.reset)

    checked("study", "validate", frdac.study.validate, config={"runs_per_level": 1})
    checked("study", "default_config_yaml", frdac.study.default_config_yaml)
    checked("study", "welch_t_test", frdac.study.welch_t_test, a=[1.0, 2.0, 3.5], b=np.array([2.0, 3.0, 4.5, 5.0]))
    if importlib.util.find_spec("yaml"):  # default_config needs python3-yaml
        checked("study", "default_config", frdac.study.default_config)

    with_props = {n for n, m in STUB_CLASSES.items()
                  if Scope(Scope(parse_stub(m).body).classes[n].body).properties()}
    assert props == with_props, "check the properties of every stub class"


# --- the checker fails on a wrong stub -------------------------------------------------------------


@pytest.mark.parametrize("modname, old, new, expected", [
    # a function missing
    ("io", "def metres_per(", "def _metres_per(", "io.metres_per: at runtime, not in the stub"),
    # a name that does not exist at runtime
    ("io", "def metres_per(", "def bogus() -> None: ...\ndef metres_per(", "io.bogus: in the stub, not at runtime"),
    # a wrong parameter name: pybind function, pybind method, pybind constructor, Python functions
    ("io", "def read_mesh(path: str,", "def read_mesh(filename: str,", "io.read_mesh"),
    ("proximity", "radius: float, max_clearance: float = ...) -> QueryResult",
     "radius: float, clearance: float = ...) -> QueryResult", "proximity.Model.query"),
    ("control", "        sigma1: float = 10.0,", "        sigma_1: float = 10.0,", "DissipativeController.__init__"),
    ("study", "    jobs: int = 1,", "    n_jobs: int = 1,", "study.run"),
    ("registration", "    seed: int = 1,\n) -> dict", "    rng_seed: int = 1,\n) -> dict", "registration.register"),
    # a wrong default, a lost keyword-only marker, a parameter dropped from one overload
    ("registration", "    seed: int = 1,\n) -> dict", "    seed: int = 2,\n) -> dict", "defaults to 2"),
    ("registration", "    affine: bool = False,\n    *,\n", "    affine: bool = False,\n", "keyword-only"),
    ("phantom", "triangles: int, seed: int, labels: Literal[True]", "triangles: int, labels: Literal[True]",
     "phantom.generate"),
    # a method missing, a property as a method, a property missing
    ("proximity", "def reset_warm_start(", "def _reset_warm_start(", "Model.reset_warm_start: at runtime"),
    ("control", "    @property\n    def index(self)", "    def index(self)", "VirtualSurgeon.index: a property"),
    ("registration", "    def num_model_features(", "    def _num_model_features(", "Tracker.num_model_features"),
])
def test_the_checker_catches_a_wrong_stub(modname, old, new, expected):
    source = stub_path(modname).read_text()
    assert old in source, f"the mutation {old!r} no longer applies to {modname}.pyi"
    problems = module_problems(modname, ast.parse(source.replace(old, new, 1)))
    assert any(expected in p for p in problems), problems


def _doc_text(obj):
    """The docstring without pybind11's leading signature line(s)."""
    doc = (getattr(obj, "__doc__", None) or "").strip()
    lines = [ln for ln in doc.splitlines() if ln.strip()]
    # pybind11 starts a function's __doc__ with "name(arg: type, ...) -> type".
    while lines and re.match(r"^\w+\(.*\)( -> .*)?$", lines[0].strip()):
        lines.pop(0)
    return "\n".join(lines).strip()


def test_every_public_function_class_method_and_property_has_a_docstring():
    missing = []
    for modname in frdac.__all__:
        if modname.startswith("_"):
            continue
        mod = getattr(frdac, modname)
        if not isinstance(mod, types.ModuleType):
            continue
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if not _doc_text(obj):
                missing.append(f"{modname}.{name}")
            if isinstance(obj, type):
                for attr, member in vars(obj).items():
                    if attr.startswith("_"):
                        continue
                    target = member.fget if isinstance(member, property) else getattr(obj, attr)
                    text = _doc_text(member) if isinstance(member, property) else _doc_text(target)
                    if not text:
                        missing.append(f"{modname}.{name}.{attr}")
    assert not missing, f"without a docstring: {missing}"
