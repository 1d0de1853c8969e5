"""Random specs for property-based and peer tests (hypothesis strategies)."""

from hypothesis import strategies as st

rates = st.floats(min_value=1e-4, max_value=2.0, allow_nan=False, allow_infinity=False)


@st.composite
def spec_mappings(draw, max_components=4, cascades=True, repair=True, order=None):
    """A random valid spec as a mapping."""
    n = draw(st.integers(1, max_components))
    comps = []
    for i in range(n):
        nmodes = draw(st.integers(1, 2))
        modes = []
        for j in range(nmodes):
            m = {"name": f"m{j}", "rate": draw(rates)}
            if repair and draw(st.booleans()):
                m["repair_rate"] = draw(rates)
            modes.append(m)
        comp = {"name": f"c{i}", "modes": modes}
        count = draw(st.integers(1, 3))
        if count > 1:
            comp["count"] = count
        comps.append(comp)
    keys = [f"{c['name']}.{m['name']}" for c in comps for m in c["modes"]]
    order = order or draw(st.sampled_from(["aggregated", "sequence"]))
    # keep the chains small: full enumeration only for two components, sequences to 3 events
    if n <= 2 and order == "aggregated":
        max_events = draw(st.one_of(st.none(), st.integers(0, 3)))
    else:
        max_events = draw(st.integers(0, 3))
    spec = {"markovsys": 1, "name": "random", "components": comps,
            "state_space": {"max_events": max_events, "order": order}}
    if cascades and len(keys) > 1 and draw(st.booleans()):
        ks = []
        for _ in range(draw(st.integers(1, 2))):
            on = draw(st.sampled_from(keys))
            then = draw(st.sampled_from([k for k in keys if k != on]))
            units = draw(st.sampled_from(["", "*all", "*2"]))
            comp = next(c for c in comps if c["name"] == then.split(".")[0])
            if units == "*2" and comp.get("count", 1) < 2:
                units = ""
            ks.append({"on": on, "then": [then + units],
                       "probability": draw(st.sampled_from([1.0, 0.5, 0.25]))})
        spec["cascades"] = ks
    return spec
