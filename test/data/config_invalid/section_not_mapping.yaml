run: 5
