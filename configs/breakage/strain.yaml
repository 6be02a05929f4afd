# A link breaks once its length exceeds factor x rest length (paper: 2).
name: strain
factor: 2.0
use_initial_rest: true   # threshold on the rest length at t = 0 (matters for relaxing laws)
