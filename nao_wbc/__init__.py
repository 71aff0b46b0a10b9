"""The body: NAO V5 model and PlaCo whole-body controllers for walk, turn, kick and stay."""
