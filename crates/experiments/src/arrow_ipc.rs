//! Trajectories as an Arrow IPC file (Feather v2): one record batch per recorded step, written as
//! it comes. pandas reads it with `read_feather`, polars with `read_ipc`; `task` is a dictionary
//! column (a categorical) over the activity names.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use altruist_sim::ACTIVITY_NAMES;
use arrow_array::types::UInt8Type;
use arrow_array::{
    ArrayRef, DictionaryArray, Float32Array, RecordBatch, StringArray, UInt8Array, UInt32Array, UInt64Array,
};
use arrow_ipc::writer::FileWriter;
use arrow_schema::{ArrowError, DataType, Field, Schema, SchemaRef};

use crate::output::OutputError;
use crate::series::TrajectoryBatch;

/// An Arrow IPC file being written.
pub(crate) struct ArrowWriter {
    writer: FileWriter<BufWriter<File>>,
    schema: SchemaRef,
    /// The activity names, shared by every batch (the file format allows one dictionary).
    names: ArrayRef,
    path: PathBuf,
}

fn err(path: &Path, e: ArrowError) -> OutputError {
    OutputError::Io { path: path.to_path_buf(), source: std::io::Error::other(e.to_string()) }
}

/// The schema of a trajectories file.
pub(crate) fn schema() -> Schema {
    Schema::new(vec![
        Field::new("step", DataType::UInt64, false),
        Field::new("robot_id", DataType::UInt32, false),
        Field::new("x", DataType::Float32, false),
        Field::new("y", DataType::Float32, false),
        Field::new("task", DataType::Dictionary(Box::new(DataType::UInt8), Box::new(DataType::Utf8)), false),
        Field::new("personal", DataType::Float32, false),
        Field::new("interactive", DataType::Float32, false),
    ])
}

impl ArrowWriter {
    pub(crate) fn new(file: BufWriter<File>, path: &Path) -> Result<ArrowWriter, OutputError> {
        let schema = Arc::new(schema());
        let writer = FileWriter::try_new(file, &schema).map_err(|e| err(path, e))?;
        let names: ArrayRef = Arc::new(StringArray::from(ACTIVITY_NAMES.to_vec()));
        Ok(ArrowWriter { writer, schema, names, path: path.to_path_buf() })
    }

    pub(crate) fn write(&mut self, b: &TrajectoryBatch) -> Result<(), OutputError> {
        let n = b.robot_id.len();
        let task = DictionaryArray::<UInt8Type>::try_new(UInt8Array::from(b.task.clone()), Arc::clone(&self.names))
            .map_err(|e| err(&self.path, e))?;
        let columns: Vec<ArrayRef> = vec![
            Arc::new(UInt64Array::from(vec![b.step; n])),
            Arc::new(UInt32Array::from(b.robot_id.clone())),
            Arc::new(Float32Array::from(b.x.clone())),
            Arc::new(Float32Array::from(b.y.clone())),
            Arc::new(task),
            Arc::new(Float32Array::from(b.personal.clone())),
            Arc::new(Float32Array::from(b.interactive.clone())),
        ];
        let batch = RecordBatch::try_new(Arc::clone(&self.schema), columns).map_err(|e| err(&self.path, e))?;
        self.writer.write(&batch).map_err(|e| err(&self.path, e))
    }

    pub(crate) fn finish(mut self) -> Result<(), OutputError> {
        self.writer.finish().map_err(|e| err(&self.path, e))?;
        let file = self.writer.into_inner().map_err(|e| err(&self.path, e))?;
        let file =
            file.into_inner().map_err(|e| OutputError::Io { path: self.path.clone(), source: e.into_error() })?;
        file.sync_all().map_err(|source| OutputError::Io { path: self.path.clone(), source })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use arrow_array::Array;
    use arrow_ipc::reader::FileReader;

    #[test]
    fn written_batches_read_back_with_their_columns() {
        let dir = std::env::temp_dir().join(format!("altruist-arrow-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.arrow");
        let file = BufWriter::new(File::create(&path).unwrap());
        let mut w = ArrowWriter::new(file, &path).unwrap();
        for step in [1u64, 2] {
            let b = TrajectoryBatch {
                step,
                robot_id: vec![0, 1, 2],
                x: vec![1.5, 2.5, 3.5],
                y: vec![0.0, -1.0, 4.25],
                task: vec![2, 7, 8],
                personal: vec![0.1, 0.2, 0.3],
                interactive: vec![-0.5, 0.0, 0.5],
            };
            w.write(&b).unwrap();
        }
        w.finish().unwrap();
        let reader = FileReader::try_new(File::open(&path).unwrap(), None).unwrap();
        assert_eq!(reader.schema().fields().len(), 7);
        let batches: Vec<RecordBatch> = reader.map(|b| b.unwrap()).collect();
        assert_eq!(batches.len(), 2);
        let second = &batches[1];
        let step = second.column(0).as_any().downcast_ref::<UInt64Array>().unwrap();
        assert_eq!(step.value(2), 2);
        let y = second.column(3).as_any().downcast_ref::<Float32Array>().unwrap();
        assert_eq!(y.value(2), 4.25);
        let task = second.column(4).as_any().downcast_ref::<DictionaryArray<UInt8Type>>().unwrap();
        let names = task.values().as_any().downcast_ref::<StringArray>().unwrap();
        assert_eq!(names.value(task.keys().value(1) as usize), "altruism");
        assert_eq!(task.len(), 3);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
