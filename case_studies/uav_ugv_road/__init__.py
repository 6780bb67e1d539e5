"""The paper's UAV–UGV road mission: builder (``build``) and continuous-energy replay
(``continuous``). See README.md."""
