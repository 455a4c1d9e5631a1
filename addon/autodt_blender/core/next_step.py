"""The panel's cue when it has nothing else to say: what to do next, in plain words, from where the
scene stands. Needs no bpy."""


def next_step(sets_chosen, model_ready, result_name, has_results):
    """One sentence. sets_chosen: both sets name something; model_ready: a model is in use;
    result_name: the object that receives the result (None when there is none); has_results: it has
    a result already."""
    if not sets_chosen:
        return "Next: choose the Source and Target sets below, then press Train."
    if not model_ready:
        return "Next: press Train. It runs in the background."
    if result_name is None:
        return "Model ready. Next: choose the Result object under Transfer."
    if not has_results:
        return f"Model ready. Next: press Transfer to animate '{result_name}'."
    return f"Done: '{result_name}' plays the result. Remove takes it away."
