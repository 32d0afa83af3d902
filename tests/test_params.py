"""Parameter sets: shipped data against the paper, validation, overrides, ``--set`` parsing."""

from __future__ import annotations

import math
import pickle
import re

import numpy as np
import pytest

from gearsym._manifest import parameter_table
from gearsym.errors import ParameterError
from gearsym.params import Params, list_param_sets, load_params, parse_set, validate

SPEC = {entry["name"]: entry for entry in parameter_table()}
CORE = [n for n, e in SPEC.items() if e["option"] is None]
OPTIONAL = [n for n, e in SPEC.items() if e["option"] is not None]

# Numbers typed from the paper (Arreyndip et al. 2018), Tables 1 and 2, in gearsym's names.
# The tables' r1 = r2 = 1.0, r3 = r4 = 0.2 follow the inertia numbering (wheel radii r2, r3);
# their D_r is D_g, K_2/K_3 are k2/k3, C_2/C_3 are c2/c3, T(0) is T_1, T_m(0) is T_m0,
# omega_i/omega_m are f_i/f_m.
TABLE1 = {
    "I1": 0.09, "I2": 0.09, "I3": 0.09, "I4": 0.09, "m2": 2.0, "m3": 2.0, "r2": 1.0, "r3": 0.2,
    "beta": math.pi / 6, "K_l": 1.0, "K_h": 0.01, "k2": 0.005, "k3": 0.005, "C_l": 0.05,
    "C_h": 0.009, "c2": 0.01, "c3": 0.01, "C_m": 0.001, "D_t": 0.01, "D_g": 0.009,
    "T_1": 50.0, "T_m0": 5.0, "f_i": 0.2, "f_m": 0.5,
}
TABLE2 = {
    "I1": 0.09, "I2": 0.09, "I3": 0.09, "I4": 0.09, "m2": 2.0, "m3": 2.0, "r2": 1.0, "r3": 0.2,
    "K_l": 10.0, "K_h": 0.1, "k2": 0.05, "k3": 0.05, "C_l": 0.5, "C_h": 0.09, "c2": 0.1,
    "c3": 0.1, "C_m": 0.01, "D_t": 0.1, "D_g": 0.09, "T_1": 50.0, "T_m0": 5.0, "f_i": 0.2,
    "f_m": 0.5,
}
# the parameters the Fig. 5 caption lists, other than beta (which is not scaled)
FIG5_CAPTION = ["K_l", "K_h", "k2", "k3", "C_l", "C_h", "c2", "c3", "C_m", "D_t", "D_g"]

PROVENANCE = re.compile(r"^(Table [12]\b|Fig\. \d+ caption\b|assumed: \S)")


def approx(value: float) -> object:
    # decimal literals in TOML vs. in Python: identical doubles, but allow for pi/6 printing
    return pytest.approx(value, rel=1e-15, abs=0.0)


# --- shipped sets -------------------------------------------------------------------------------
def test_shipped_sets_are_the_ones_the_paper_uses():
    expected = {"table1", "table2", "fig5-low", "fig5-x10", "fig7-beta-pi6", "fig7-beta-pi12",
                "fig9-fm-0.05", "fig9-fm-0.5", "fig10-fi-0.02", "fig10-fi-0.2"}
    assert set(list_param_sets()) == expected


@pytest.mark.parametrize("name", list_param_sets())
def test_every_shipped_set_validates_with_documented_provenance(name):
    p = load_params(name)
    validate(p)                              # no exception
    assert set(CORE) <= set(p)               # every core parameter, nothing defaulted
    assert set(p) == set(SPEC)               # the shipped sets also carry the option values
    assert p.name == name and p.description
    for key, text in p.provenance.items():
        assert PROVENANCE.match(text), f"{name}: provenance of {key} is {text!r}"


def test_table1_matches_the_paper():
    p = load_params("table1")
    for key, value in TABLE1.items():
        assert p[key] == approx(value), key
        assert p.provenance[key].startswith("Table 1"), key


def test_table2_matches_the_paper_and_inherits_beta_as_an_assumption():
    p = load_params("table2")
    for key, value in TABLE2.items():
        assert p[key] == approx(value), key
        assert p.provenance[key].startswith("Table 2"), key
    assert p["beta"] == approx(math.pi / 6)
    assert p.provenance["beta"].startswith("assumed: Table 2 gives no helix angle")


def test_values_the_paper_does_not_give_are_marked_assumed():
    p = load_params("table1")
    for key in ("K_m0", "K_0", "sigma", "e_0", "f_e", "T_0", "T_j", "w_j", *OPTIONAL):
        assert p.provenance[key].startswith("assumed: "), key


def test_fig5_x10_is_table2_in_every_parameter_of_table2():
    # independent check: the caption's "increased by a factor of 10" reproduces Table 2
    p = load_params("fig5-x10")
    for key, value in TABLE2.items():
        assert p[key] == approx(value), key


def test_fig5_x10_is_ten_times_the_caption_terms_and_table1_elsewhere():
    low, high = load_params("fig5-low"), load_params("fig5-x10")
    assert low == load_params("table1")
    for key in SPEC:
        expected = 10.0 * low[key] if key in FIG5_CAPTION else low[key]
        assert high[key] == pytest.approx(expected, rel=1e-12), key
    for key in FIG5_CAPTION:
        assert high.provenance[key].startswith("Fig. 5 caption")


@pytest.mark.parametrize(("name", "key", "value"), [
    ("fig7-beta-pi6", "beta", math.pi / 6),
    ("fig7-beta-pi12", "beta", math.pi / 12),
    ("fig9-fm-0.05", "f_m", 0.05),
    ("fig9-fm-0.5", "f_m", 0.5),
    ("fig10-fi-0.02", "f_i", 0.02),
    ("fig10-fi-0.2", "f_i", 0.2),
])
def test_figure_variants_change_one_parameter_of_table2(name, key, value):
    p, base = load_params(name), load_params("table2")
    assert p[key] == approx(value)
    assert {k for k in SPEC if p[k] != base[k]} <= {key}
    assert p.provenance[key].startswith(f"Fig. {name[3:].split('-')[0]} caption")


# --- validation ---------------------------------------------------------------------------------
def _valid() -> dict[str, float]:
    return load_params("table1").to_dict()


def _name_with(constraint: str) -> str:
    return next(n for n in CORE if SPEC[n]["constraint"] == constraint)


@pytest.mark.parametrize(("constraint", "bad"), [
    ("positive", 0.0), ("positive", -1.0),
    ("nonnegative", -1e-12),
    ("helix", math.pi / 2), ("helix", -math.pi / 2), ("helix", 2.0),
])
def test_each_constraint_kind_rejects(constraint, bad):
    name = _name_with(constraint)
    values = _valid() | {name: bad}
    with pytest.raises(ParameterError, match=re.escape(name)):
        validate(values)


@pytest.mark.parametrize(("constraint", "good"), [
    ("positive", 1e-300), ("nonnegative", 0.0), ("helix", -1.5), ("any", -7.0),
])
def test_each_constraint_kind_accepts(constraint, good):
    validate(_valid() | {_name_with(constraint): good})


def test_frequencies_are_nonnegative_and_amplitudes_signed():
    # a frequency's sign is a phase flip, not a physical choice; an amplitude's is
    for name in ("f_m", "f_e", "f_i", "w_j"):
        assert SPEC[name]["constraint"] == "nonnegative", name
        with pytest.raises(ParameterError, match=re.escape(name)):
            validate(_valid() | {name: -1.0})
    for name in ("e_0", "T_0", "T_j", "T_1", "T_m0"):
        validate(_valid() | {name: -1.0})


def test_helix_angle_in_degrees_gets_a_hint():
    with pytest.raises(ParameterError, match=r"in degrees, write 0\.5235"):
        validate(_valid() | {"beta": 30.0})


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_rejected(bad):
    with pytest.raises(ParameterError, match="not finite"):
        validate(_valid() | {"T_1": bad})      # even where any sign is allowed


@pytest.mark.parametrize("bad", ["1.0", True, None, [1.0]])
def test_non_numeric_rejected(bad):
    with pytest.raises(ParameterError, match="not a number"):
        validate(_valid() | {"K_l": bad})


def test_unknown_name_suggests_close_match():
    with pytest.raises(ParameterError, match=r"unknown parameter 'K_L' \(did you mean 'K_l'\?\)"):
        validate(_valid() | {"K_L": 1.0})


def test_missing_core_rejected_but_option_parameters_may_be_absent():
    values = {k: v for k, v in _valid().items() if k not in OPTIONAL}
    validate(values)
    p = Params(values)
    assert not set(OPTIONAL) & set(p)
    with pytest.raises(ParameterError, match=r"missing parameters: I1, sigma"):
        validate({k: v for k, v in values.items() if k not in ("I1", "sigma")})


def test_all_problems_reported_at_once_in_one_line():
    values = _valid() | {"K_L": 1.0, "I1": -1.0, "T_0": math.nan}
    del values["sigma"]
    with pytest.raises(ParameterError) as info:
        validate(values)
    msg = str(info.value)
    assert "\n" not in msg and msg.count("; ") == 3
    for part in ("'K_L'", "missing parameter: sigma", "I1 = -1", "T_0 = nan"):
        assert part in msg


# --- files --------------------------------------------------------------------------------------
def test_bad_file_reports_all_three_problems_with_the_path(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(
        '[meta]\ndescription = "three problems"\nbase = "table1"\n\n'
        "[parameters]\n"
        "Kl = 2.0          # unknown name (K_l)\n"
        "I2 = -0.09        # not positive\n"
        'beta = "pi/6"     # not a number\n'
        "\n[provenance]\nI2 = \"assumed: test\"\n",
        encoding="utf-8")
    with pytest.raises(ParameterError) as info:
        load_params(path)
    msg = str(info.value)
    assert str(path) in msg and "\n" not in msg
    assert "unknown parameter 'Kl' (did you mean 'K_l'?)" in msg
    assert "I2 = -0.09 must be positive" in msg
    assert "beta = 'pi/6' is not a number" in msg


def test_user_file_inherits_and_is_loaded_by_path(tmp_path):
    (tmp_path / "mine.toml").write_text(
        '[meta]\nbase = "table2"\n[parameters]\nK_l = 3\n[provenance]\nK_l = "assumed: test"\n',
        encoding="utf-8")
    (tmp_path / "child.toml").write_text('[meta]\nbase = "mine.toml"\n', encoding="utf-8")
    p = load_params(str(tmp_path / "child.toml"))   # base relative to the file naming it
    assert p.name == "child" and p["K_l"] == 3.0 and isinstance(p["K_l"], float)
    assert p.provenance["K_l"] == "assumed: test"
    assert p["C_l"] == 0.5 and p.provenance["C_l"] == "Table 2"


def test_file_structure_problems(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text('[meta]\nbase = "table1"\ncolour = 1\n[parameter]\nK_l = 2.0\n'
                    '[provenance]\nepsilonn = "x"\n', encoding="utf-8")
    msg = str(pytest.raises(ParameterError, load_params, path).value)
    assert "[parameter]" in msg and "'parameters'" in msg
    assert "meta.colour" in msg and "'epsilonn'" in msg


def test_circular_base_rejected(tmp_path):
    (tmp_path / "a.toml").write_text('[meta]\nbase = "b.toml"\n', encoding="utf-8")
    (tmp_path / "b.toml").write_text('[meta]\nbase = "a.toml"\n', encoding="utf-8")
    with pytest.raises(ParameterError, match="circular"):
        load_params(tmp_path / "a.toml")


def test_missing_file_and_syntax_error_name_the_path(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ParameterError, match=re.escape(str(missing))):
        load_params(missing)
    broken = tmp_path / "broken.toml"
    broken.write_text("[parameters]\nK_l = = 1\n", encoding="utf-8")
    with pytest.raises(ParameterError, match=r"TOML syntax error in .*broken\.toml"):
        load_params(broken)


def test_unknown_set_name_suggests():
    with pytest.raises(ParameterError, match=r"unknown parameter set 'tabel1' \(did you mean 'table1'"):
        load_params("tabel1")


# --- the Params object --------------------------------------------------------------------------
def test_params_is_an_immutable_validated_mapping():
    p = load_params("table1")
    assert list(p) == [n for n in SPEC if n in p]            # manifest order
    with pytest.raises(TypeError):
        p["beta"] = 0.1                                      # type: ignore[index]
    with pytest.raises(AttributeError):
        p.name = "x"                                         # type: ignore[misc]
    q = p.replace(beta=0.3, T_j=-1)
    assert q["beta"] == 0.3 and p["beta"] == approx(math.pi / 6)
    assert q.provenance["beta"].startswith("override (was 0.5235987755982988: ")
    assert q.provenance["beta"].endswith("Table 1 ('Pressure angle' beta = pi/6, the helix "
                                         "angle; also the Fig. 5 caption))")
    with pytest.raises(ParameterError, match=r"beta = 2 .*; unknown|unknown .*beta = 2"):
        p.replace(beta=2.0, betta=0.1)
    assert pickle.loads(pickle.dumps(q)) == q and hash(q) == hash(p.replace(beta=0.3, T_j=-1))
    assert p.to_dict() == dict(p) and type(p.to_dict()) is dict


def test_load_params_overrides_are_validated_together_with_the_file():
    p = load_params("table2", beta=math.pi / 12)
    assert p["beta"] == load_params("fig7-beta-pi12")["beta"]
    with pytest.raises(ParameterError) as info:
        load_params("table2", I1=0.0, K_h=-1.0)
    assert "I1 = 0 must be positive" in str(info.value) and "K_h = -1" in str(info.value)


def test_as_array_follows_the_given_order_and_names_missing_option_parameters():
    p = load_params("table1")
    names = ["beta", "I1", "T_1"]
    assert np.array_equal(p.as_array(names), np.array([p["beta"], p["I1"], p["T_1"]]))
    assert p.as_array(names).dtype == np.float64
    bare = Params({k: v for k, v in p.items() if k not in OPTIONAL})
    with pytest.raises(ParameterError, match=r"epsilon \(needed by the option backlash=smooth\)"):
        bare.as_array(["I1", "epsilon"])
    with pytest.raises(TypeError):
        p.as_array("beta")


# --- --set NAME=VALUE ---------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "value"), [
    ("0.3", 0.3), ("1e-3", 1e-3), ("-2", -2.0), ("pi/12", math.pi / 12), ("2*pi", 2 * math.pi),
    ("-pi/6", -math.pi / 6), ("(1+pi)/2", (1 + math.pi) / 2), (" pi ", math.pi),
])
def test_parse_set_values(text, value):
    assert parse_set([f"beta={text}"]) == {"beta": value}


def test_parse_set_strips_and_keeps_names():
    assert parse_set(["K_l = 2", "beta=0.3"]) == {"K_l": 2.0, "beta": 0.3}
    assert parse_set([]) == {} and parse_set(None) == {}


def test_parse_set_reports_every_bad_item_and_evaluates_nothing():
    items = ["beta", "K_l=", "C_m=__import__('os').getcwd()", "x=1/0", "y=2**3", "z=1", "z=2",
             "=4"]
    msg = str(pytest.raises(ParameterError, parse_set, items).value)
    assert msg.count("; ") == len(items) - 2      # 7 problems ("z=1" is fine)
    for part in ("'beta'", "'K_l='", "__import__", "'1/0'", "'2**3'", "z given twice", "'=4'"):
        assert part in msg


def test_module_docstring_example_runs():
    import doctest

    import gearsym.params

    result = doctest.testmod(gearsym.params, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
