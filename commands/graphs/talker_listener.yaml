# The smallest graph: one agent talks, one listens, each in its own process.
#   ima launch talker_listener
#   ima launch --inline talker_listener --set talker.count=3
graph: talker_listener
clock: wall
agents:
  talker:
    kind: talker
    rate: 2
    params: {text: hello, count: 10}
  listener:
    kind: listener
    inputs:
      words: talker/words
