# Table 4: the paper scenario with a scheduled flight time t_f = 300 s (Γ scaled by
# controllers.gamma_schedule [D11]). Everything else is paper_tf600.
base: paper_tf600
name: paper_tf300
integration:
  tf: 300.0
