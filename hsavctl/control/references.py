"""What a controller law receives besides the measured state (hsavctl/law.py ``ref``), by index:
the altitude command filter's output h_d [ft] and its first three derivatives, the velocity
command filter's V_d [ft/s] and its first two (the third-order filters of docs/design-choices.md),
the unfiltered commands, the scheduled open-loop changes of the elevator [rad] and throttle
(``Law.schedule``: the open-loop kind flies them, any law may add them), and the states of the
elevator's and throttle channel's actuators (their positions; equal to the command's last value
for no model: the ideal actuator has no state)."""

H_D, H_D1, H_D2, H_D3, V_D, V_D1, V_D2, H_CMD, V_CMD, ELEV_DELTA, THR_DELTA, ELEV_ACTUATOR, THR_ACTUATOR = range(13)
N_REF = 13
