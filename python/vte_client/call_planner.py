"""Splits a batch into calls that keep within the server's limits
(GetModelMetadataResponse.limits), as `vte-client embed` does: greedily, in
input order, a new call starting when the next item would exceed the
items, total steps or message bytes of one call. An item that alone
exceeds a limit still goes in a call of its own, for the server to refuse
(RESOURCE_EXHAUSTED), since splitting one trajectory would change its
embedding.
"""

# Room left in a request for what the caller did not count: the ModelSpec
# and other fields are counted by the caller, list wrappers and count fields
# take at most this many bytes.
_FRAMING_BYTES = 32


def _bound(limit):
    """A limit the server did not state (0) does not bind."""
    return limit if limit > 0 else float("inf")


def _varint_size(n):
    size = 1
    while n >= 0x80:
        n >>= 7
        size += 1
    return size


def field_bytes(message_bytes):
    """Bytes a sub-message of `message_bytes` takes as a field (tag < 16)."""
    return 1 + _varint_size(message_bytes) + message_bytes


def plan(items, max_items, max_steps, max_bytes, base_bytes):
    """Slices of `items` (each a (steps, bytes) pair) for one call each.

    max_items, max_steps, max_bytes: the server's per-call limits (0 = none);
    base_bytes: the serialized size of the request without the items.
    """
    max_items, max_steps = _bound(max_items), _bound(max_steps)
    budget = _bound(max_bytes) - base_bytes - _FRAMING_BYTES
    calls, start, steps, size = [], 0, 0, 0
    for i, (item_steps, item_bytes) in enumerate(items):
        if i > start and (i - start >= max_items or steps + item_steps > max_steps
                          or size + item_bytes > budget):
            calls.append(slice(start, i))
            start, steps, size = i, 0, 0
        steps += item_steps
        size += item_bytes
    if start < len(items):
        calls.append(slice(start, len(items)))
    return calls


def plan_trajectories(trajectories, limits, base_bytes):
    """Call slices for a list of vte.v1.Trajectory messages."""
    items = [(t.steps, field_bytes(t.ByteSize())) for t in trajectories]
    return plan(items, limits.max_trajectories_per_call, limits.max_total_steps_per_call,
                limits.max_message_bytes, base_bytes)


def plan_rows(count, row_values, limits, base_bytes):
    """Call slices for `count` packed rows of `row_values` floats each
    (embeddings, or states), at most limits.max_states_per_call per call."""
    return plan([(0, 4 * row_values)] * count, limits.max_states_per_call, 0,
                limits.max_message_bytes, base_bytes)
