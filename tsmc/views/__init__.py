"""Views: matplotlib figures and the meshcat replay."""
