"""Paths in the bending plane, turned into timed folding-angle waypoints and `beta` commands.

paths      straight lines and circular arcs, sampled in (x, y)
waypoints  IK of every sample; a path that leaves the workspace is refused, saying where
timing     time scaling of joint-space waypoints under velocity and acceleration limits
plan       the pipeline and the list of `beta` commands a host sends
plot       PNG of a plan: path in the workspace, beta1/beta2 and their rates against time
"""
