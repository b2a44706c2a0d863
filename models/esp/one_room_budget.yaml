# The budget the one-room eSP tables in README.md and docs/esp.md were measured with: 60 SP
# frames of exploring and 150 s of simulated time (the defaults are now the paper's 250
# steps and 300 s, which houses need). Reproduce those tables with
#   sp-drake esp run --config models/esp/one_room_budget.yaml ...
max_sim_time: 150.0
explore:
  max_steps: 60
