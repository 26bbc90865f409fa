"""Draws served from blocks (fmus/common/draw_blocks.py) are the draws made one at a time,
number for number, and a block's state restores the stream mid-block."""
from __future__ import annotations

import json

import numpy as np
import pytest

from subjugator.fmus.common.draw_blocks import DrawBlock


def generator(seed: int = 11) -> np.random.Generator:
    return np.random.Generator(np.random.PCG64(seed))


@pytest.mark.parametrize("kind, method", [("normal", "standard_normal"), ("uniform", "random")])
def test_blocks_give_the_draws_of_one_call_a_step(kind: str, method: str) -> None:
    one_at_a_time, blocked = generator(), generator()
    block = DrawBlock(blocked, 6, kind, rows=16)
    for step in range(40):                       # two and a half blocks
        expected = getattr(one_at_a_time, method)(6).tolist()
        assert (block.next() if step % 2 else block.next_array().tolist()) == expected
    for _ in range(8):                           # the rest of the third block
        getattr(one_at_a_time, method)(6)
    assert blocked.bit_generator.state == one_at_a_time.bit_generator.state


def test_set_up_draws_before_the_first_block_stay_the_generators() -> None:
    plain, blocked = generator(), generator()
    assert plain.standard_normal(2).tolist() == blocked.standard_normal(2).tolist()
    assert DrawBlock(blocked, 3).next() == plain.standard_normal(3).tolist()


@pytest.mark.parametrize("taken", [0, 5, 16, 21])
def test_the_state_restores_the_stream_mid_block(taken: int) -> None:
    block = DrawBlock(generator(), 4, rows=16)
    for _ in range(taken):
        block.next()
    saved = json.loads(json.dumps(block.state()))      # as pythonfmu serialises the FMU state
    expected = [block.next() for _ in range(30)]
    restored = DrawBlock(generator(99), 4, rows=16)
    restored.restore(saved)
    assert [restored.next() for _ in range(30)] == expected


def test_rows_are_read_only_and_a_kind_is_checked() -> None:
    row = DrawBlock(generator(), 2).next_array()
    with pytest.raises(ValueError):
        row[0] = 1.0
    with pytest.raises(KeyError, match="poisson"):
        DrawBlock(generator(), 2, "poisson")


@pytest.mark.parametrize("taken", [0, 5, 15, 16])
def test_a_row_given_back_leaves_the_stream_and_its_state_as_they_were(taken: int) -> None:
    """A refused step gives its row back (the plant's, when a motor command is not
    finite): the state is then the one before, also where the row drew a new block."""
    block, reference = DrawBlock(generator(), 4, rows=16), DrawBlock(generator(), 4, rows=16)
    for _ in range(taken):
        block.next()
        reference.next()
    before = block.state()
    row = block.next_array().tolist()
    block.give_back()
    assert block.state() == before
    assert block.next() == row == reference.next()


def test_the_rest_of_a_block_is_the_rows_next_array_would_give() -> None:
    """take_rest (an ensemble's draw of all its runs' rows at once) gives the rows that as
    many next_array calls give, and leaves the stream where they leave it."""
    one, other = (DrawBlock(np.random.Generator(np.random.PCG64(5)), 8, rows=16) for _ in range(2))
    one.next_array()
    other.next_array()
    taken = np.concatenate([one.take_rest(), one.take_rest()])      # the first block's rest, the second block
    expected = np.array([other.next_array() for _ in range(len(taken))])
    np.testing.assert_array_equal(taken, expected)
    assert taken.shape == (15 + 16, 8)
    np.testing.assert_array_equal(one.next_array(), other.next_array())
