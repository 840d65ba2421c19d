"""check-paper, Appendix B: the 28-DOF vehicle's printed equations against the derivation.

The classification of a few clear cases, each of which can be checked by hand:
- a printed symmetric pair that is the derivation's (car/DVA bounce) is a match;
- the DVA roll row's asymmetric k_ey term is a paper-error with symmetry evidence;
- roll-lateral couplings through points below a CoG differ only by the paper's height sign;
- the car-body roll gravity term: derived -(m_c + m_e) g h_ssc + m_e g h_sce (negative), printed +4 m_c g h_ssc;
- every printed row is classified, the OCR garbage runs are ocr-unreadable.
"""

import json

import pytest
import sympy as sp

from railsym.derive import paper_check as pc
from tests.conftest import run_cli

#: One xdist worker derives the 28-DOF model for Appendix B once (derive.paper_check caches it in the
#: process) for this module and for test_cli.py's check-paper and reproduce tests (``--dist loadgroup``).
pytestmark = pytest.mark.xdist_group("appendix_b_derivation")

STATUSES = {"match", "paper-error", "ocr-unreadable", "convention"}
PRINTED_ROWS = ["ws1.y", "ws1.yaw", "frame1.y", "frame1.z", "frame1.roll", "frame1.pitch", "frame1.yaw",
                "car.y", "car.z", "car.roll", "car.pitch", "car.yaw",
                "dva.y", "dva.z", "dva.roll", "dva.pitch", "dva.yaw"]


@pytest.fixture(scope="module")
def items():
    from railsym.paper.appendix_b import appendix_b_items

    return {it["id"]: it for it in appendix_b_items()}


@pytest.fixture(scope="module")
def symbolic():
    return {it["id"]: it for it in pc.appendix_b_items()}


def test_every_printed_row_is_classified(symbolic):
    for row in PRINTED_ROWS:
        it = symbolic[f"B:{row}"]
        assert it["status"] in STATUSES
        assert {"id", "status", "paper", "derived", "detail"} <= set(it)
    assert all(it["status"] in STATUSES for it in symbolic.values())
    # term ids name a row that is printed and a matrix the paper uses
    for tid in symbolic:
        if tid.count(":") == 2 and "[" in tid:
            row, term = tid.split(":")[1], tid.split(":")[2]
            assert row in PRINTED_ROWS and term.split("[")[0] in {"M", "C", "K", "Ku", "Cu"}


def test_json_serialisable_and_unique_ids(items):
    json.dumps(list(items.values()))
    assert len(items) == len(set(items))


def test_symmetric_printed_pair_is_match(symbolic):
    # K[car.z, dva.z] = -4 k_ez printed in both rows: the derivation's. Matches get no term item.
    assert symbolic["B:car.z"]["status"] == "match"
    assert symbolic["B:dva.z"]["status"] == "match"
    assert "B:car.z:K[dva.z]" not in symbolic and "B:dva.z:K[car.z]" not in symbolic
    # an OCR-repaired term (k_ev -> k_ey) that then equals the derivation is listed as a match
    assert symbolic["B:car.y:K[dva.roll]"]["status"] == "match"


def test_dva_roll_asymmetry_is_paper_error_with_symmetry_evidence(symbolic):
    it = symbolic["B:dva.roll:K[dva.y]"]
    assert it["status"] == "paper-error"
    assert "symmetry" in it["evidence"] and "breaks the symmetry of K" in it["detail"]
    assert "twin" in it["evidence"]  # its damping twin +4 h_sse c_ey has the other sign
    # the car-side term whose transpose B:car.y prints is missing from the row
    miss = symbolic["B:dva.roll:K[car.y]"]
    assert miss["status"] == "paper-error" and "symmetry" in miss["evidence"]
    assert symbolic["B:dva.roll"]["status"] == "paper-error"


def test_height_sign_convention(symbolic):
    # primary point h_psf below the frame CoG: derived +2 h_psf k_py, printed -2 h_psf k_py
    it = symbolic["B:ws1.y:K[frame1.roll]"]
    assert it["status"] == "convention" and "h_psf" in it["detail"]
    assert symbolic["B:car.y"]["status"] == "convention"
    assert pc.b_paper_convention(sp.sympify("2*h_psf*kpy")) == sp.sympify("-2*h_psf*kpy")
    # gravity is physical: not flipped
    assert pc.b_paper_convention(sp.sympify("-g*h_ssc*mc")) == sp.sympify("-g*h_ssc*mc")


def test_lex_ley_swap_in_car_roll(symbolic):
    it = symbolic["B:car.roll:K[car.roll]"]
    assert it["status"] == "paper-error"
    assert {"l_ex/l_ey", "gravity", "twin"} <= set(it["evidence"])


def test_context_reading_of_h_sse():
    ck = pc.appendix_b_checker()
    h_sse = sp.Symbol("h_sse")
    key = sp.Symbol("key")
    assert ck.read(4 * h_sse ** 2 * key, "car.roll", "car.roll")[0] == 4 * sp.Symbol("h_sce") ** 2 * key
    assert ck.read(4 * h_sse ** 2 * key, "dva.roll", "dva.roll")[0] == 4 * sp.Symbol("h_see") ** 2 * key
    assert ck.read(4 * h_sse ** 2 * key, "car.roll", "dva.roll")[0] == 4 * sp.Symbol("h_see") * sp.Symbol("h_sce") * key
    assert ck.read(4 * h_sse * key, "car.y", "dva.roll")[0] == 4 * sp.Symbol("h_see") * key


def test_track_inputs_map_to_axle_boxes(symbolic):
    assert pc.b_input_id("zw11") == "axlebox1_p.z" and pc.b_input_id("zw22") == "axlebox2_m.z"
    # every printed Ku/Cu term of the frame rows (4 inputs each) equals -Bu/-Bv: no term item is not a match
    assert symbolic["B:frame1.z"]["status"] == "match"
    for tid, it in symbolic.items():
        if tid.startswith(("B:frame1.z:", "B:frame1.roll:", "B:frame1.pitch:")) and (":Ku[" in tid or ":Cu[" in tid):
            assert it["status"] == "match", tid


def test_creep_terms_are_missing(symbolic):
    for tid in ("B:ws1.y:C[ws1.y]", "B:ws1.yaw:C[ws1.yaw]", "B:ws1.yaw:Ku[rail1.y]"):
        assert symbolic[tid]["status"] == "paper-error" and "creep" in symbolic[tid]["evidence"]
    assert symbolic["B:contact"]["status"] == "paper-error"


def test_paper_wheelset_model_is_recognised(symbolic):
    # +2 h_da k_py psi_w1 in the wheelset lateral row: no geometric coupling, but the paper's model
    it = symbolic["B:ws1.y:K[ws1.yaw]"]
    assert it["status"] == "paper-error" and "wheelset-model" in it["evidence"]
    # ws2's term contradicts even that model
    assert "sign" in symbolic["B:frame1.yaw:K[ws2.yaw]"]["evidence"]
    text = pc.wheelset_variant_text((pc.MODEL_DIR / pc.B_MODEL_FILE).read_text())
    assert text.count('b = { body = "ws1", point = ["h_da", "h_dp", 0] }') == 1
    assert text.count('b = { body = "ws2", point = ["-h_da", "h_dp", 0] }') == 1


def test_ocr_damage_is_marked(symbolic):
    frags = [it for tid, it in symbolic.items() if tid.startswith("B:fragment")]
    assert len(frags) == 8 and all(it["status"] == "ocr-unreadable" for it in frags)
    assert symbolic["B:frame1.yaw:C[frame1.yaw]"]["status"] == "ocr-unreadable"  # duplicated term


def test_gravity_finding_sign():
    ck = pc.appendix_b_checker()
    g = pc.gravity_finding(ck.model)
    mc, me, grav, h_ssc, h_sce = sp.symbols("mc me g h_ssc h_sce")
    assert sp.expand(g["derived_expr"] - (-(mc + me) * grav * h_ssc + me * grav * h_sce)) == 0
    assert g["matches_expected"] and g["sign_derived"] == "negative" and g["sign_printed"] == "positive"
    assert sp.expand(g["printed_expr"] - 4 * mc * grav * h_ssc) == 0
    # the DVA hangs from its mounts: a restoring pendulum term
    assert sp.expand(pc.gravity_terms(ck.model)["dva.roll"] - me * grav * sp.Symbol("h_see")) == 0


def test_gravity_numbers(items):
    n = items["B:car.roll:gravity"]["numbers"]
    # -(38000 + 6000) * 9.81 * 0.738 + 6000 * 9.81 * 0.65 and 4 * 38000 * 9.81 * 0.738
    assert n["derived_Nm_per_rad"] == pytest.approx(-(44000 * 0.738 - 6000 * 0.65) * 9.81, rel=1e-9)
    assert n["printed_Nm_per_rad"] == pytest.approx(4 * 38000 * 9.81 * 0.738, rel=1e-9)


def test_stability_evidence(items):
    from railsym.paper.appendix_b import baseline

    assert all(v < 0 for v in baseline().values())  # the derived vehicle is stable at 300 and 350 km/h
    wm = items["B:stability:wheelset-model"]
    assert wm["status"] == "paper-error" and all(v > 0 for v in wm["stability"].values())
    assert "unstable" in items["B:ws1.yaw:K[ws1.yaw]"]["evidence"]
    # the l_ex/l_ey slip and the gravity term alone keep the vehicle stable
    assert all(v < 0 for v in items["B:car.roll:K[car.roll]"]["stability"].values())
    assert items["B:stability:printed-without-wheelsets"]["status"] == "match"


def test_cli_group(capsys):
    code, out, _ = run_cli(["check-paper", "--only", "appendix_b", "--json"], capsys)
    assert code == 0
    data = json.loads(out)
    ids = [it["id"] for it in data["items"]]
    assert ids and all(i.startswith("B:") for i in ids)
    assert {f"B:{r}" for r in PRINTED_ROWS} <= set(ids)


def test_existing_checks_still_work():
    ids = {it["id"] for it in pc.symbolic_items()}
    assert "eq1" in ids and any(i.startswith("C:") for i in ids)
