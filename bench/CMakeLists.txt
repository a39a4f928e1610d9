# bench/: programs printing figures and ratios; never timed assertions.
