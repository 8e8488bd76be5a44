"""Robots: loading URDFs and Pinocchio models, the paper's two robots, known forces."""
