"""The one normalisation every model uses: fitted per feature with a floored std, it normalises and
unnormalises numpy arrays and torch tensors alike (keeping their type, dtype and device), its
document round-trips through JSON and a width other than the one expected is refused; bad vectors
are refused; a model's normalisation of several parts writes one document per part and names the
part a document lacks."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
import torch

from rhino_bt.normalisation import STD_FLOOR, Normalisation, NormalisationParts


@dataclass(frozen=True)
class _Parts(NormalisationParts):
    """A normalisation of two parts, as a model's."""

    left: Normalisation
    right: Normalisation


def test_a_normalisation_is_fitted_per_feature_round_trips_and_floors_the_std() -> None:
    values = np.stack([np.arange(10.0), np.full(10, 4.0)], axis=1).reshape(5, 2, 2)
    norm = Normalisation.fit(values)
    assert norm.dim == 2 and norm.mean.dtype == np.float32 and norm.std.dtype == np.float32
    np.testing.assert_allclose(norm.mean, [4.5, 4.0])
    np.testing.assert_allclose(norm.std, [np.arange(10.0).std(), STD_FLOOR], rtol=1e-6)
    assert Normalisation.fit(torch.as_tensor(values)).to_dict() == norm.to_dict()
    np.testing.assert_allclose(Normalisation.fit(values, std_floor=0.5).std[1], 0.5)
    back = Normalisation.from_dict(json.loads(json.dumps(norm.to_dict())), dim=2)
    np.testing.assert_array_equal(back.mean, norm.mean)
    np.testing.assert_array_equal(back.std, norm.std)
    identity = Normalisation.identity(3)
    np.testing.assert_array_equal(identity.mean, np.zeros(3))
    np.testing.assert_array_equal(identity.std, np.ones(3))


def test_it_normalises_and_unnormalises_arrays_and_tensors_alike() -> None:
    rows = np.random.default_rng(0).normal(2.0, 3.0, size=(200, 3))
    rows[:, 1] = 0.25  # a feature that never changed
    norm = Normalisation.fit(rows)
    z = norm.normalise(rows)
    assert isinstance(z, np.ndarray) and z.dtype == np.float64 and np.isfinite(z).all()
    np.testing.assert_allclose(z.mean(0), 0.0, atol=1e-5)
    np.testing.assert_allclose(norm.unnormalise(z), rows, atol=1e-5)
    as32 = norm.normalise(rows.astype(np.float32))
    assert as32.dtype == np.float32
    tensor = norm.unnormalise(torch.zeros(4, 3))
    assert isinstance(tensor, torch.Tensor) and tensor.dtype == torch.float32
    np.testing.assert_allclose(tensor[0].numpy(), norm.mean)
    double = norm.normalise(torch.as_tensor(rows, dtype=torch.float64))
    assert double.dtype == torch.float64
    torch.testing.assert_close(norm.unnormalise(double), torch.as_tensor(rows))
    assert norm.normalise(torch.zeros(2, 3, dtype=torch.long)).dtype == torch.float32


def test_bad_vectors_rows_and_documents_are_refused() -> None:
    with pytest.raises(ValueError, match="NaN or infinite"):
        Normalisation.fit(np.array([[0.0, np.nan]]))
    with pytest.raises(ValueError, match="no rows"):
        Normalisation.fit(np.zeros((0, 3)))
    with pytest.raises(ValueError, match="scalar"):
        Normalisation.fit(np.float64(1.0))
    with pytest.raises(ValueError, match="std positive"):
        Normalisation(np.zeros(2), np.array([1.0, 0.0]))
    with pytest.raises(ValueError, match="differ in length"):
        Normalisation(np.zeros(2), np.ones(3))
    with pytest.raises(ValueError, match="must be a vector"):
        Normalisation(np.zeros((2, 2)), np.ones((2, 2)))
    with pytest.raises(ValueError, match="lacks 'std'"):
        Normalisation.from_dict({"mean": [0.0]})
    with pytest.raises(ValueError, match="67 features was expected, this one has 2"):
        Normalisation.from_dict(Normalisation.identity(2).to_dict(), dim=67)


def test_parts_write_one_document_each_and_name_the_part_a_document_lacks() -> None:
    parts = _Parts(Normalisation.fit(np.arange(6.0).reshape(3, 2)), Normalisation.identity(1))
    document = json.loads(json.dumps(parts.to_dict()))
    assert document == {"left": parts.left.to_dict(), "right": parts.right.to_dict()}
    back = _Parts.from_dict(document)
    assert isinstance(back, _Parts) and back.to_dict() == document
    lacks = r"_Parts has the parts \['left', 'right'\]; this document lacks 'right' \(its keys: \['left', 'other'\]\)"
    with pytest.raises(ValueError, match=lacks):
        _Parts.from_dict({"left": document["left"], "other": {}})
    with pytest.raises(ValueError, match=r"_Parts\.right: .*lacks 'mean'"):
        _Parts.from_dict({"left": document["left"], "right": {}})
    with pytest.raises(ValueError, match="a _Parts document is a dict of its parts, got a list"):
        _Parts.from_dict([])  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"_Parts\.right must be a Normalisation"):
        _Parts(parts.left, np.zeros(2))  # type: ignore[arg-type]
