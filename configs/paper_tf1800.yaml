# Table 4: the paper scenario with a scheduled flight time t_f = 1800 s (Γ scaled by
# controllers.gamma_schedule [D11]). Everything else is paper_tf600.
base: paper_tf600
name: paper_tf1800
integration:
  tf: 1800.0
