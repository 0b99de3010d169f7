"""Benchmarks: `python -m act_iace.bench {data,model,train,sim}` print one JSON object each."""
