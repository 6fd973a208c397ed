# A seeded simulated loop in lockstep: the walker owns the clock, the follower steers it toward
# its target, the tape writes every message down. Same messages inline and as processes.
#   ima launch walker_sim
graph: walker_sim
clock: sim
clock_owner: walker
lockstep: true
agents:
  walker:
    kind: walker
    rate: 20
    params: {seed: 7, steps: 200}
    inputs: {cmd: follower/cmd}
  follower:
    kind: follower
    params: {target: 2.0, rate: 10}
    inputs: {pose: walker/pose}
  tape:
    kind: tape
    inputs: {in0: walker/pose, in1: follower/cmd}
