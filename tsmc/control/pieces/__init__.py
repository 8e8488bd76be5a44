"""The pieces of a sliding-mode law: reaching terms, adaptation laws, the barrier."""
