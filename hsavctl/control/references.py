"""The filtered references a controller law receives (hsavctl/law.py ``ref``), by index: the
altitude command filter's output h_d [ft] and its first three derivatives, the velocity command
filter's V_d [ft/s] and its derivative (the third-order filters of docs/design-choices.md)."""

H_D, H_D1, H_D2, H_D3, V_D, V_D1 = range(6)
N_REF = 6
