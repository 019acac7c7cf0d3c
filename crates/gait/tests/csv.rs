use gait::csv::{CsvSink, HEADER};
use gait::{Genome, Settings, Simulator, Trace};

#[test]
fn the_csv_has_the_header_one_row_per_sample_and_exact_floats() {
    let sim = Simulator::new(Settings::default()).unwrap();
    let mut sink = CsvSink::new(Vec::new(), false).unwrap();
    let costs = sim.rollout(&Genome::EXAMPLE, &mut sink).unwrap();
    let text = String::from_utf8(sink.finish().unwrap()).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(HEADER));
    assert_eq!(
        HEADER,
        "t,theta2,theta3,theta2_cmd,theta3_cmd,V2,q2,V3,q3,x_b,x_foot,y_foot,stance"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, sim.steps() + 1);

    let mut trace = Trace::default();
    sim.rollout(&Genome::EXAMPLE, &mut trace).unwrap();
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 13);
        let nums: Vec<f64> = row[..12].iter().map(|x| x.parse().unwrap()).collect();
        let s = trace.sample(k).unwrap();
        let expected = [
            s.t,
            s.angles.hip,
            s.angles.knee,
            s.commanded.hip,
            s.commanded.knee,
            s.neurons.hip.v,
            s.neurons.hip.q,
            s.neurons.knee.v,
            s.neurons.knee.q,
            s.x_b,
            s.foot.x,
            s.foot.y,
        ];
        for (c, (a, b)) in nums.iter().zip(expected).enumerate() {
            assert_eq!(a.to_bits(), b.to_bits(), "row {k} column {c}");
        }
        assert_eq!(row[12], if s.stance { "1" } else { "0" });
    }
    // The parsed x_b column reproduces J1 exactly.
    let sum: f64 = rows[1..].iter().map(|r| r[9].parse::<f64>().unwrap()).sum();
    assert_eq!(-sum, costs.j1);
}
