"""`Genome` and `Settings`: by name, as arrays, validated with the Rust errors' messages."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import cpgwalk

HIP = dict(A=0.9, A_f=0.35, tau_s=0.6, tau_m=0.12, sigma_f=1.6, sigma_s=4.0)
KNEE = dict(A=1.2, A_f=0.45, tau_s=0.5, tau_m=0.1, sigma_f=2.2, sigma_s=6.0)


def test_genome_by_name() -> None:
    g = cpgwalk.Genome(hip=HIP, knee=KNEE)
    example = cpgwalk.Genome.example()
    assert cpgwalk.Genome(**example.to_dict()) == example != g
    assert g.hip == HIP and g.knee == KNEE
    assert g.to_dict() == {"hip": HIP, "knee": KNEE}
    assert g["knee.sigma_s"] == 6.0
    assert len(g) == 12


def test_genome_array_round_trip() -> None:
    g = cpgwalk.Genome(hip=HIP, knee=KNEE)
    a = g.to_array()
    assert a.shape == (12,) and a.dtype == np.float64
    assert list(a) == list(HIP.values()) + list(KNEE.values())
    assert [g[n] for n in cpgwalk.GENE_NAMES] == list(a)
    assert cpgwalk.Genome.from_array(a) == g


def test_pickle() -> None:
    g = cpgwalk.Genome.example()
    s = cpgwalk.Settings(duration=3.0, l1=0.12)
    assert pickle.loads(pickle.dumps(g)) == g
    assert pickle.loads(pickle.dumps(s)) == s


@pytest.mark.parametrize("joint", ["hip", "knee"])
@pytest.mark.parametrize("gene", ["A", "A_f", "tau_s", "tau_m", "sigma_f", "sigma_s"])
def test_nan_gene_is_a_value_error_naming_it(joint: str, gene: str) -> None:
    genes = {"hip": dict(HIP), "knee": dict(KNEE)}
    genes[joint][gene] = math.nan
    with pytest.raises(ValueError, match=rf"^genome\.{joint}\.{gene} = NaN is not a finite") as e:
        cpgwalk.Genome(**genes)
    assert isinstance(e.value, cpgwalk.InvalidParameterError)
    assert isinstance(e.value, cpgwalk.CpgwalkError)
    assert e.value.field == f"genome.{joint}.{gene}"


@pytest.mark.parametrize("value", [0.0, -0.1])
def test_tau_m_must_be_positive(value: float) -> None:
    with pytest.raises(ValueError, match=r"^genome\.knee\.tau_m = -?0(\.1)? must be > 0"):
        cpgwalk.Genome(hip=HIP, knee=dict(KNEE, tau_m=value))
    with pytest.raises(ValueError, match=r"genome\.knee\.tau_m"):
        cpgwalk.Genome.from_array([*HIP.values(), 1.2, 0.45, 0.5, value, 2.2, 6.0])


def test_missing_and_unknown_genes() -> None:
    with pytest.raises(ValueError, match=r"genome\.hip\.sigma_s is missing"):
        cpgwalk.Genome(hip={k: v for k, v in HIP.items() if k != "sigma_s"}, knee=KNEE)
    with pytest.raises(ValueError, match=r"genome\.knee\.tau is not a gene"):
        cpgwalk.Genome(hip=HIP, knee=dict(KNEE, tau=1.0))
    with pytest.raises(ValueError, match=r"genome\.hip\.A = x is not a number"):
        cpgwalk.Genome(hip=dict(HIP, A="x"), knee=KNEE)
    with pytest.raises(ValueError, match=r"genome\.hip must be a mapping"):
        cpgwalk.Genome(hip=1.0, knee=KNEE)  # type: ignore[arg-type]
    with pytest.raises(KeyError, match="not a gene name"):
        cpgwalk.Genome.example()["hip.B"]


@pytest.mark.parametrize("shape", [(11,), (13,), (1, 12), (2, 6)])
def test_wrong_array_shape(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"shape \(12,\)"):
        cpgwalk.Genome.from_array(np.ones(shape))
    with pytest.raises(ValueError, match=r"shape \(12,\)"):
        cpgwalk.simulate(np.ones(shape))


def test_settings_defaults_are_the_spec() -> None:
    s = cpgwalk.Settings()
    assert (s.duration, s.dt, s.pulse_period, s.pulse_width) == (10.0, 0.001, 1.0, 0.1)
    assert (s.l1, s.l2, s.hip_height, s.energy_weight) == (0.1, 0.1, 0.18, 1.0)
    assert s.steps == 10_000
    # The defaults of the Rust Settings: a gait file without settings reads as Settings().
    text = cpgwalk.Gait(cpgwalk.Genome.example()).to_json()
    assert cpgwalk.Gait.from_json(text).settings == s
    genome = text.split('"genome": ', 1)[1].split(',\n  "settings"')[0]
    bare = f'{{"genome": {genome}}}'
    assert cpgwalk.Gait.from_json(bare).settings == s


def test_settings_replace_and_dict() -> None:
    s = cpgwalk.Settings().replace(duration=2.0, l1=0.12)
    assert s.duration == 2.0 and s.l1 == 0.12 and s.l2 == 0.1
    assert s.to_dict()["leg"] == {"l1": 0.12, "l2": 0.1, "hip_height": 0.18}
    with pytest.raises(ValueError, match=r'"speed" is not a setting'):
        s.replace(speed=1.0)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(dt=0.0), r"^settings\.dt = 0: must be a positive finite"),
        (dict(dt=math.nan), r"^settings\.dt = NaN"),
        (dict(duration=0.0105), r"^settings\.duration = 0\.0105: must be a positive whole number"),
        (dict(pulse_width=2.0), r"^settings\.pulse_width = 2: must be a whole number"),
        (dict(l1=-0.1), r"^settings\.leg\.l1 = -0\.1"),
        (dict(energy_weight=math.inf), r"^settings\.energy_weight = inf"),
    ],
)
def test_bad_settings(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(cpgwalk.InvalidParameterError, match=message):
        cpgwalk.Settings(**kwargs)
