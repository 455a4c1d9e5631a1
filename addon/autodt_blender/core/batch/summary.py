"""The table a batch ends with: one row per pair (its method, training time, animations and frames
written, errors), then each error in full, one line per task."""


def rows(plan, outcomes):
    """[(pair, method, training s, animations done/all, frames written, errors)] as strings."""
    out = []
    for training in plan.trainings:
        t = outcomes.get(training.id, {"ok": False, "error": "not run"})
        transfers = [outcomes.get(x.id, {"ok": False, "error": "not run"}) for x in plan.transfers_of(training.id)]
        seconds = f"{t['seconds']:.1f}" if t.get("ok") else "-"
        if t.get("earlier"):
            seconds += " (earlier)"
        errors = sum(1 for o in [t] + transfers if not o.get("ok") and not o.get("skipped"))
        out.append((training.id, t.get("method") or "-", seconds,
                    f"{sum(1 for o in transfers if o.get('ok'))}/{len(transfers)}",
                    str(sum(o.get("frames", 0) for o in transfers if o.get("ok"))), str(errors) if errors else "-"))
    return out


def table(plan, outcomes):
    """The summary as text: a Markdown table and the error lines."""
    header = ("pair", "method", "training s", "animations", "frames written", "errors")
    body = rows(plan, outcomes)
    widths = [max(len(r[i]) for r in [header] + body) for i in range(len(header))]
    lines = ["| " + " | ".join(c.ljust(w) for c, w in zip(r, widths)) + " |" for r in [header] + body]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    for task in plan.trainings + plan.transfers:
        outcome = outcomes.get(task.id)
        if outcome and not outcome.get("ok") and not outcome.get("skipped"):
            lines.append(f"error: {task.id}: {outcome['error']}")
    return "\n".join(lines)


def failed(outcomes):
    return [o for o in outcomes.values() if not o.get("ok")]
