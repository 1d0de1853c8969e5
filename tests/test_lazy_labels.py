"""``Solution.at(t)`` as a lazy mapping and the labels written in bulk (issue 29 item 5).

The reference is the eager code ``at()`` had: every label written one state at a
time with :func:`markovsys.labels.aggregated_label` / ``sequence_label`` and
``dict(zip(labels, map(float, row)))``.
"""

import pickle

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import markovsys as ms
from markovsys.chain._labels import LabelLookup, aggregated_labels
from markovsys.labels import TRUNCATED, aggregated_label, sequence_label
from specgen import spec_mappings


def eager_labels(chain):
    keys, space = chain.mode_keys, chain.space
    out = []
    for i in range(chain.n_states):
        if i == space.truncated:
            out.append(TRUNCATED)
        elif space.sequences is not None:
            out.append(sequence_label(space.sequences[i], keys))
        else:
            out.append(aggregated_label(space.counts[i], keys))
    return out


def near_misses(labels):
    """Spellings the chain never writes: reordered terms, '*1', unknown modes, blanks."""
    out = ["truncated", "", " nominal", "nominal ", "zz.failed", "c0.m0*1", "c0.m0*9",
           "c0.m0+c0.m0", "c9.m0", "c0.m0>", ">"]
    for lab in labels:
        for sep in "+>":
            parts = lab.split(sep)
            if len(parts) > 1:
                out.append(sep.join(reversed(parts)))
        if "*" not in lab and lab not in ("nominal", "truncated"):
            out.append(lab + "*1")
    return [m for m in out if m not in set(labels)]


class TestLazyMappingEqualsTheEagerDict:
    @settings(max_examples=60, deadline=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(spec_mappings())
    def test_keys_order_values_len_contains_and_misses(self, mapping):
        chain = ms.build_chain(ms.spec_from_mapping(mapping))
        sol = ms.solve(chain, [0.5, 3.0])
        labels = eager_labels(chain)
        misses = near_misses(labels)
        # lookups before any label is written (the parsed path), then after (the dict)
        self.check_lookups(sol, labels, misses)
        if chain.space.sequences is None:
            assert "labels" not in chain.__dict__
        assert list(chain.labels) == labels
        for k, t in enumerate(sol.times):
            eager = dict(zip(labels, map(float, sol.probabilities[k])))
            lazy = sol.at(t)
            assert len(lazy) == len(eager)
            assert list(lazy) == list(eager)  # keys and order
            assert list(lazy.items()) == list(eager.items())
            assert list(lazy.values()) == list(eager.values())
            assert all(type(v) is float for v in lazy.values())
            assert lazy == eager and eager == lazy and lazy.to_dict() == eager
            assert dict(lazy) == eager and repr(lazy) == repr(eager)
            np.testing.assert_array_equal(sol.probabilities_at(t), sol.probabilities[k])
        self.check_lookups(sol, labels, misses)

    @staticmethod
    def check_lookups(sol, labels, misses):
        for k, t in enumerate(sol.times):
            lazy = sol.at(t)
            for i, lab in enumerate(labels):
                assert lab in lazy and lazy[lab] == float(sol.probabilities[k, i])
                assert sol.chain.index(lab) == i
            for miss in misses:
                assert miss not in lazy and lazy.get(miss, -1.0) == -1.0
                with pytest.raises(KeyError) as err:
                    lazy[miss]
                assert err.value.args == (miss,)  # as a dict's KeyError

    def test_inequality_and_read_only(self):
        chain = ms.build_chain(ms.spec_from_mapping(
            {"markovsys": 1, "name": "u", "components": [
                {"name": "a", "count": 2, "modes": [{"name": "failed", "rate": 1.0}]}]}))
        sol = ms.solve(chain, [1.0, 2.0])
        assert sol.at(1.0) != sol.at(2.0) and sol.at(1.0) != {"nominal": 1.0}
        with pytest.raises(TypeError):
            sol.at(1.0)["nominal"] = 0.0  # type: ignore[index]
        with pytest.raises(ValueError):
            sol.probabilities_at(1.0)[0] = 0.0
        with pytest.raises(TypeError):
            sol.at(1.0)[["nominal"]]  # type: ignore[index]  # unhashable, as in a dict
        assert pickle.loads(pickle.dumps(sol.at(1.0))) == sol.at(1.0)


class TestBulkLabels:
    @settings(max_examples=200, deadline=None)
    @given(st.integers(1, 6).flatmap(lambda m: st.tuples(
        st.lists(st.lists(st.integers(0, 12), min_size=m, max_size=m), min_size=1, max_size=30),
        st.permutations([f"k{j}.x{j % 3}" for j in range(m)]))))
    def test_equal_to_aggregated_label_row_by_row(self, drawn):
        rows, keys = drawn
        counts = np.array(rows)
        assert aggregated_labels(counts, keys) == [aggregated_label(r, keys) for r in counts]

    def test_lookup_without_int64_codes_falls_back_to_a_dict(self):
        keys = [f"c{j}.f" for j in range(40)]
        counts = np.eye(40, dtype=np.int64) * 6000  # radix 6001 ** 40 overflows int64
        look = LabelLookup(counts, keys, None)
        assert look.by_label is not None
        assert [look.find(f"c{j}.f*6000") for j in range(40)] == list(range(40))
        assert look.find("c0.f*5999") is None and look.find("c0.f") is None

    def test_lookup_skips_the_truncated_row_wherever_it_is(self):
        counts = np.array([[-1, -1], [0, 0], [1, 0], [0, 2], [1, 1]])
        keys = ["b.y", "a.x"]
        look = LabelLookup(counts, keys, 0)
        labels = aggregated_labels(counts, keys, 0)
        assert [look.find(lab) for lab in labels] == [0, 1, 2, 3, 4]
        assert LabelLookup(counts[1:], keys, None).find(TRUNCATED) is None

    def test_at_writes_no_label_until_asked(self):
        comps = [{"name": f"u{i:02d}", "modes": [{"name": "failed", "rate": 1e-3,
                                                   "repair_rate": 0.1}]} for i in range(10)]
        chain = ms.build_chain(ms.spec_from_mapping({"markovsys": 1, "name": "ten",
                                                     "components": comps}))
        p = ms.solve(chain, [10.0], method="uniformization").at(10.0)
        assert p["u03.failed+u07.failed"] > 0
        assert "labels" not in chain.__dict__  # the lookup parsed the label
        list(p)
        assert "labels" in chain.__dict__
