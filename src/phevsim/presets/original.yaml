# phevsim preset "original": the team's first model, with its known mistakes.
# It is the thesis preset with every advancement switched off - data only, no code branch.
base: thesis
name: original
description: the reference team's first model, all advancements off
advancements:
  all: false
