"""Signals held during start-up, SIGTERM raised as Terminated."""

import os
import signal

import pytest

from pendulab.interrupts import Terminated, interrupts_held, sigterm_as_interrupt


def test_ctrl_c_inside_the_block_is_raised_at_its_end():
    reached_end_of_block = False
    with pytest.raises(KeyboardInterrupt) as caught:
        with interrupts_held():
            os.kill(os.getpid(), signal.SIGINT)
            reached_end_of_block = True
    assert reached_end_of_block and not isinstance(caught.value, Terminated)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_sigterm_inside_the_block_is_raised_as_terminated_at_its_end():
    with sigterm_as_interrupt():
        with pytest.raises(Terminated):
            with interrupts_held():
                os.kill(os.getpid(), signal.SIGTERM)
                os.kill(os.getpid(), signal.SIGINT)  # the first signal decides


def test_a_quiet_block_raises_nothing_and_restores_the_handlers():
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)
    with interrupts_held():
        pass
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGINT)) == before
