"""The plants: tsmc's RK4 plant on Pinocchio, and MuJoCo."""
