"""How training chose the transfer method, in plain words for the panel's details and the batch
script's log: each candidate's measured error on the held-out pairs, the chosen one marked. Reads the
model info dict of autodt.read_model_info; needs no bpy."""

#: The candidates as a person reads them.
TITLES = {"vcgan": "Networks", "direct": "Direct", "retrieval": "Nearest example", "examples": "Direct + examples",
          "blend": "Direct + networks"}


def title(method):
    return TITLES.get(method, method)


def choice_lines(info):
    """["Transfer: Networks, the least error", "Error on 5 held-out poses:", "Networks 0.0108 (chosen)", ...]
    or, where the choice went by how alike the results are posed to their sources alone (the
    agreement; the sets' own nearest poses 1.00), those figures; where a refinement (Direct +
    networks) took the place of what it refines by less error, the errors and why; for a model
    trained without the choice, one line saying how the method was decided."""
    method = info.get("transfer_method", "vcgan")
    errors = info.get("candidate_errors") or {}
    if not errors:
        how = "its examples fit direct transfer" if method == "direct" else "the direct fit did not hold"
        return [f"Transfer: {title(method)} ({how})"]
    pairs = info.get("validation_pairs", 0)
    refines = info.get("choice_refines")
    if refines:
        figures = errors
        lines = [f"Transfer: {title(method)}: {title(refines)} posed most like the source, the networks where it "
                 "misses the examples' motion (less error)", f"Error on {pairs} held-out poses:"]
        form = "{:.4f}"
    elif info.get("choice_by_agreement"):
        figures = info.get("candidate_agreement") or {}
        lines = [f"Transfer: {title(method)}, posed most like the source",
                 f"Pose likeness on {pairs} held-out poses:"]
        form = "{:.2f}"
    else:
        figures = errors
        lines = [f"Transfer: {title(method)}, the least error", f"Error on {pairs} held-out poses:"]
        form = "{:.4f}"
    for name, figure in sorted(figures.items(), key=lambda item: item[1]):
        lines.append(f"{title(name)} {form.format(figure)}" + ("  (chosen)" if name == method else ""))
    return lines
