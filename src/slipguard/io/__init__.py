"""Reading and writing tables and logs (CSV, Parquet, ROS 2 bags)."""
