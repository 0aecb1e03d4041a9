import math

import pytest

from pendulab.errors import OptionError
from pendulab.limits import MAX_SAMPLES, check_size


def test_sizes_within_the_limit_pass_as_ints():
    assert check_size(12.7, 100, "samples", "x") == 12
    assert check_size(MAX_SAMPLES, MAX_SAMPLES, "samples", "x") == MAX_SAMPLES


@pytest.mark.parametrize("size", [MAX_SAMPLES + 1, 1e300, math.inf, math.nan])
def test_sizes_beyond_the_limit_name_the_cause_and_the_limit(size):
    with pytest.raises(OptionError, match=r"^--fs 1e7 over 12 s gives .* samples, more than "
                                          r"the limit of 5,000,000$"):
        check_size(size, MAX_SAMPLES, "samples", "--fs 1e7 over 12 s")
